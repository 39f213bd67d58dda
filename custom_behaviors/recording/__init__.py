"""Rerun recordings of evaluation episodes, and `custom-behaviors view`, which merges them.

- `trace`: `EpisodeTrace`, one episode with its learned reward and the teacher's intent;
- `writer`: `record_episodes`, traces to one .rrd and its sidecar;
- `series`, `arm`, `layout`: the plots, the 3D scene and the blueprint of a trace;
- `sidecar`: the .npz of arrays beside each .rrd, read back by the viewer;
- `viewing`: `view_run`, a run's recordings merged into one and shown;
- `scene_model`: what a recording draws besides the episode (tasks describe their shapes in it).

The names below load their module on first use: importing the package, or `scene_model` from it
(every task does), must not load rerun.
"""

from __future__ import annotations

import importlib
from typing import Any

_MODULE_OF = {
    "EpisodeTrace": "trace",
    "traces_for_episodes": "trace",
    "record_episodes": "writer",
    "view_run": "viewing",
}
__all__ = list(_MODULE_OF)


def __getattr__(name: str) -> Any:
    if name not in _MODULE_OF:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(importlib.import_module(f"{__name__}.{_MODULE_OF[name]}"), name)
