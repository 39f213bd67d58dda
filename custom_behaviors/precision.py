"""The arithmetic of gradient steps: fp32, or bf16 autocast where the CPU multiplies it natively.

r_theta's updates (`--reward-precision`) and SAC's (`--sac-precision`) share it. Under bf16 the
matrix products run in bfloat16 while weights, optimisers and losses stay fp32.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from typing import Literal, get_args

import torch

Precision = Literal["fp32", "bf16"]
PRECISIONS: tuple[str, ...] = get_args(Precision)


def native_bf16() -> bool:
    """Whether this CPU multiplies bfloat16 natively (AMX or avx512_bf16): only then is bf16
    autocast faster; elsewhere it is emulated and slower than fp32."""
    probes = ("_is_amx_tile_supported", "_is_avx512_bf16_supported")  # torch.cpu, private
    return any(bool(getattr(torch.cpu, name, lambda: False)()) for name in probes)


@contextlib.contextmanager
def training_precision(precision: Precision) -> Iterator[None]:
    """The context a training step's forward pass runs in: bf16 autocast, or nothing for fp32.

    Measured in benchmarks/README.md: r_theta's update steps 2.5-2.85x faster on an Intel Xeon
    with AMX ("Reward precision"); SAC's training env steps 1.17x fp32's at one torch thread and
    1.04x at two on an AMD EPYC Zen 4 ("SAC precision").
    """
    # No cast cache: autocast keeps its bf16 copy of each weight until the context exits, and an
    # optimiser step inside the context does not refresh it, so a later forward (SAC's actor
    # loss after the critic's step, the next gradient step) would read the old weights.
    bf16 = precision == "bf16"
    with torch.autocast("cpu", dtype=torch.bfloat16, enabled=bf16, cache_enabled=False):
        yield
