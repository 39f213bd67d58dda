"""The blueprint of a recording: per trace, the arm in 3D beside its plots.

One trace: the 3D view (with the trace's note in a tab behind it) on the left; on the right,
stacked, the learned reward against the intent, the press depth and the contact kind. Up to
`GRID_LIMIT` traces sit side by side in a grid, to compare teachers or training stages at a
glance; more go in tabs, one per trace, where a grid cell would be too small to read.
"""

from __future__ import annotations

from collections.abc import Sequence

import rerun.blueprint as rrb

GRID_LIMIT = 4


def trace_view(root: str, label: str) -> rrb.Container:
    """The views of the trace under entity root `root`, titled `label`."""
    return rrb.Horizontal(
        rrb.Tabs(
            rrb.Spatial3DView(origin=f"{root}/scene", name="arm"),
            rrb.TextDocumentView(origin=f"{root}/about", name="about"),
        ),
        rrb.Vertical(
            rrb.TimeSeriesView(
                origin=f"{root}/plots/reward",
                name="learned reward vs intent",
                plot_legend=rrb.Corner2D.LeftTop,
            ),
            rrb.TimeSeriesView(origin=f"{root}/plots/press_depth", name="press depth (mm)"),
            rrb.TimeSeriesView(
                origin=f"{root}/plots/contact",
                name="contact (0 none, 1 fingertip, 2 side, 3 both)",
                axis_y=rrb.ScalarAxis(range=(-0.2, 3.2)),
            ),
            row_shares=[2, 1, 1],
        ),
        column_shares=[3, 2],
        name=label,
    )


def blueprint_for(traces: Sequence[tuple[str, str]]) -> rrb.Blueprint:
    """A blueprint for (entity root, label) pairs, on the timeline "step"."""
    views = [trace_view(root, label) for root, label in traces]
    if len(views) == 1:
        body: rrb.Container = views[0]
    elif len(views) <= GRID_LIMIT:
        body = rrb.Grid(*views, grid_columns=2)
    else:
        body = rrb.Tabs(*views)
    return rrb.Blueprint(
        body,
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline="step", state="expanded"),
    )
