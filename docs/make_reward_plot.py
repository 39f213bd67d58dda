"""Plot one recorded episode of a run: the teacher's intent and the learned reward, and the press.

    python docs/make_reward_plot.py RUN_DIR [--out docs/reward_vs_intent.png]
        [--recording eval_20000] [--episode 0]

Reads the sidecar .npz that training writes beside each rerun recording (no policy is run) and
draws, against the step: the teacher's per-step intent with the learned reward r_theta put on
the intent's scale by a least-squares affine fit over the episode (the same series as the rerun
view), and below it the button's press depth with the contact kind. By default the newest
recording's first episode.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only: no display needed
import matplotlib.pyplot as plt
import numpy as np

from custom_behaviors.errors import UserError
from custom_behaviors.recording.series import (
    FIT_SERIES_NAME,
    affine_fit,
    contact_codes,
)
from custom_behaviors.recording.sidecar import load_sidecar
from custom_behaviors.recording.trace import EpisodeTrace
from custom_behaviors.recording.viewing import recording_sidecars

CONTACT_NAMES = ("none", "fingertip", "side", "both")


def pick_trace(run_dir: Path, recording: str | None, episode: int) -> EpisodeTrace:
    """Episode `episode` of the named recording (default: the newest). Raises UserError."""
    sidecars = recording_sidecars(run_dir)
    if recording is None:
        path = sidecars[-1]
    else:
        named = [p for p in sidecars if p.stem == recording]
        if not named:
            names = ", ".join(p.stem for p in sidecars)
            raise UserError(f"no recording {recording!r} in {run_dir}; there are: {names}")
        path = named[0]
    traces = load_sidecar(path).traces
    if not 0 <= episode < len(traces):
        raise UserError(
            f"--episode {episode} is out of range: {path.stem} has episodes 0-{len(traces) - 1}"
        )
    return traces[episode]


def plot_trace(trace: EpisodeTrace, out: Path) -> Path:
    """Write the two-panel figure of one trace to `out` (PNG, 150 dpi)."""
    steps = np.arange(1, len(trace.episode) + 1)
    fit = affine_fit(trace.learned_reward, trace.intent)
    figure, (reward_axis, press_axis) = plt.subplots(
        2, 1, figsize=(8, 5.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]}
    )
    # The intent wide and pale beneath, so a close fit on top of it still shows both.
    reward_axis.plot(
        steps,
        trace.intent,
        color="tab:orange",
        linewidth=4,
        alpha=0.6,
        label=f"intent ({trace.teacher})",
    )
    reward_axis.plot(
        steps,
        fit.apply(trace.learned_reward),
        color="tab:blue",
        label=(
            f"{FIT_SERIES_NAME}: {fit.scale:.3g} r "
            f"{'-' if fit.offset < 0 else '+'} {abs(fit.offset):.3g}"
        ),
    )
    shown = np.concatenate([trace.intent, fit.apply(trace.learned_reward)])
    # At least the intent's [0, 1], and never clipping the fit.
    reward_axis.set_ylim(min(-0.05, shown.min() - 0.05), max(1.05, shown.max() + 0.05))
    reward_axis.set_ylabel("intent scale [0, 1]")
    reward_axis.set_title(f"{trace.label}: correlation of r_theta and intent {fit.correlation:.2f}")
    reward_axis.legend(loc="best", fontsize="small")
    reward_axis.grid(alpha=0.3)

    depth_mm = 1000.0 * np.asarray(trace.episode.press_depth)
    press_axis.plot(steps, depth_mm, color="0.3", label="press depth (mm)")
    top = max(1.0, 1.1 * float(depth_mm.max()))  # depth is >= 0; a flat zero stays at the bottom
    press_axis.set_ylim(-0.05 * top, top)
    press_axis.set_ylabel("press depth (mm)")
    press_axis.set_xlabel("step")
    press_axis.grid(alpha=0.3)
    contact = contact_codes(trace.episode)
    contact_axis = press_axis.twinx()  # a category, on its own axis: not to be read as depth
    contact_axis.step(steps, contact, where="post", color="tab:green", alpha=0.7, label="contact")
    contact_axis.set_yticks(range(len(CONTACT_NAMES)), CONTACT_NAMES)
    contact_axis.set_ylim(-0.3, len(CONTACT_NAMES) - 0.7)
    handles = [*press_axis.get_legend_handles_labels()[0]]
    handles += contact_axis.get_legend_handles_labels()[0]
    press_axis.legend(handles=handles, loc="best", fontsize="small")

    figure.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=150)
    plt.close(figure)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="the run directory (holds recordings/)")
    parser.add_argument(
        "--out", type=Path, default=Path("docs/reward_vs_intent.png"), help="PNG to write"
    )
    parser.add_argument(
        "--recording", default=None, help="recording name, e.g. eval_20000 (default: the newest)"
    )
    parser.add_argument("--episode", type=int, default=0, help="episode index within the recording")
    args = parser.parse_args(argv)
    try:
        out = plot_trace(pick_trace(args.run_dir, args.recording, args.episode), args.out)
    except UserError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
