"""The per-step plots of a recorded episode, and the affine fit of r_theta to the intent's scale.

Entities under `<root>`, on the timeline "step":
- `plots/reward/intent`: the teacher's per-step intent, in [0, 1];
- `plots/reward/learned_fit`: the learned reward r_theta put on the intent's scale by a
  least-squares affine fit over the episode (a * r + b ~ intent): r_theta's scale and offset are
  arbitrary (Bradley-Terry sees only differences of sums), so only its shape can be compared;
- `plots/reward/learned`: instead of the two above, for a teacher with no per-step intent (a
  person): r_theta as it is, since there is nothing to fit it to;
- `plots/press_depth`: how far the cap is pushed down, millimetres;
- `plots/contact`: contact kind, 0 none, 1 fingertip, 2 side, 3 both;
- `about`: a Markdown note: label, teacher, the fit's a and b, and its correlation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import rerun as rr

from custom_behaviors.episode import EpisodeRecord

CONTACT_NONE, CONTACT_FINGERTIP, CONTACT_SIDE, CONTACT_BOTH = 0, 1, 2, 3
CONTACT_LEGEND = "0 none, 1 fingertip, 2 side, 3 both"
FIT_SERIES_NAME = "learned reward (affine fit to intent)"
RAW_SERIES_NAME = "learned reward r_theta"


@dataclass(frozen=True)
class AffineFit:
    """intent ~ scale * learned_reward + offset, least squares over one episode."""

    scale: float
    offset: float
    correlation: float  # Pearson r of reward and intent; 0 when either is constant

    def apply(self, learned_reward: np.ndarray) -> np.ndarray:
        return self.scale * np.asarray(learned_reward, dtype=np.float64) + self.offset


def affine_fit(learned_reward: np.ndarray, intent: np.ndarray) -> AffineFit:
    """The least-squares a, b with a * learned_reward + b ~ intent.

    A constant reward carries no shape to fit: a = 0 and b = mean intent (the best constant).
    """
    reward = np.asarray(learned_reward, dtype=np.float64)
    target = np.asarray(intent, dtype=np.float64)
    reward_centred, target_centred = reward - reward.mean(), target - target.mean()
    reward_power = float(reward_centred @ reward_centred)
    target_power = float(target_centred @ target_centred)
    if reward_power <= 1e-12 * max(1.0, float(reward @ reward)):
        return AffineFit(scale=0.0, offset=float(target.mean()), correlation=0.0)
    covariance = float(reward_centred @ target_centred)
    scale = covariance / reward_power
    correlation = covariance / np.sqrt(reward_power * target_power) if target_power > 0 else 0.0
    offset = float(target.mean() - scale * reward.mean())
    return AffineFit(scale=scale, offset=offset, correlation=float(correlation))


def contact_codes(episode: EpisodeRecord) -> np.ndarray:
    """(T,) contact kind per step: 0 none, 1 fingertip, 2 side, 3 both."""
    fingertip = np.asarray(episode.fingertip_contact, dtype=bool)
    side = np.asarray(episode.side_contact, dtype=bool)
    return fingertip * CONTACT_FINGERTIP + side * CONTACT_SIDE


def log_series(
    rec: rr.RecordingStream,
    root: str,
    label: str,
    teacher: str,
    episode: EpisodeRecord,
    learned_reward: np.ndarray,
    intent: np.ndarray | None,
    steps: np.ndarray,
) -> None:
    """Log the plots and the note of one episode under `root`, each series in one call.

    `intent` None (a teacher with no per-step intent) plots r_theta alone, unfitted.
    """
    timeline = [rr.TimeColumn("step", sequence=steps)]
    depth_mm = 1000.0 * np.asarray(episode.press_depth, dtype=np.float64)
    contact = contact_codes(episode).astype(np.float64)
    # entity: (values, series name, colour, width in points). The intent is drawn wide, so a
    # close fit on top of it still shows both.
    series: dict[str, tuple[np.ndarray, str, tuple[int, int, int], float]] = {}
    if intent is None:
        series["reward/learned"] = (
            np.asarray(learned_reward, dtype=np.float64),
            RAW_SERIES_NAME,
            (31, 119, 180),
            1.5,
        )
        reward_note = (
            f"- *{RAW_SERIES_NAME}* as learned: **{teacher}** gives no per-step intent to set "
            "beside it, only scores of whole episodes\n"
        )
    else:
        fit = affine_fit(learned_reward, intent)
        intent = np.asarray(intent, dtype=np.float64)
        series["reward/intent"] = (intent, f"intent ({teacher})", (230, 120, 20), 4.0)
        series["reward/learned_fit"] = (
            fit.apply(learned_reward),
            FIT_SERIES_NAME,
            (31, 119, 180),
            1.5,
        )
        reward_note = (
            f"- *{FIT_SERIES_NAME}* = a * r_theta + b with a = {fit.scale:.4g}, "
            f"b = {fit.offset:.4g} (least squares over this episode); correlation of r_theta "
            f"and intent: {fit.correlation:.3f}\n"
        )
    series["press_depth"] = (depth_mm, "press depth (mm)", (120, 120, 120), 1.5)
    series["contact"] = (contact, f"contact: {CONTACT_LEGEND}", (44, 160, 44), 1.5)
    for name, (values, title, color, width) in series.items():
        path = f"{root}/plots/{name}"
        # The contact kind is a category: hold it between steps instead of drawing ramps.
        interpolation = "StepAfter" if name == "contact" else None
        style = rr.SeriesLines(
            names=title, colors=color, widths=width, interpolation_mode=interpolation
        )
        rec.log(path, style, static=True)
        rec.send_columns(path, indexes=timeline, columns=rr.Scalars.columns(scalars=values))
    note = (
        f"### {label}\n\n"
        f"- teacher: **{teacher}**; {len(episode)} steps; pressed: {episode.success}\n"
        f"{reward_note}"
        f"- TCP path colour: learned reward r_theta, viridis from this episode's lowest (dark) "
        f"to highest (bright)\n"
        f"- contact: {CONTACT_LEGEND} (side: any other part of the hand or fingers)\n"
    )
    rec.log(f"{root}/about", rr.TextDocument(note, media_type=rr.MediaType.MARKDOWN), static=True)
