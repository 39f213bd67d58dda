"""Kendall's tau-b: how much of one ranking survives in another.

One definition for every use: noisy scores against true ones (the paper reports ~0.8 and
~0.65), r_theta's returns against the teacher's scores (reward fidelity), and the synthetic
problem's learned returns against its known ones.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import kendalltau


def kendall_tau_b(a: Sequence[float] | np.ndarray, b: Sequence[float] | np.ndarray) -> float:
    """Kendall's tau-b between two equally long sequences (tau-b corrects for ties).

    1 means the same ranking, -1 the reverse; NaN if either sequence is constant.
    """
    first, second = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if first.shape != second.shape or first.ndim != 1 or len(first) < 2:
        raise ValueError(
            f"kendall_tau_b needs two 1-D sequences of equal length >= 2, got shapes "
            f"{first.shape} and {second.shape}"
        )
    return float(kendalltau(first, second, variant="b").statistic)
