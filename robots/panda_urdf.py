"""The Franka Panda URDF that example-robot-data installs, with its mesh paths resolved.

PyBullet and Pinocchio both read this one text, so the kinematics the controller computes are
those of the body the simulator moves. Nothing is copied into the repository: the
`package://` mesh paths are rewritten to the installed share directory at run time.
"""

from __future__ import annotations

import functools
import os
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

from custom_behaviors.cached_files import text_file
from custom_behaviors.errors import UserError

_PANDA_URDF = "example-robot-data/robots/panda_description/urdf/panda.urdf"


def _share_directory() -> Path:
    """The cmeel share directory that holds example-robot-data's robots."""
    try:
        dist = distribution("example-robot-data")
    except PackageNotFoundError:
        raise UserError(
            "the Panda model comes from example-robot-data; "
            "install it: pip install example-robot-data"
        ) from None
    share = Path(str(dist.locate_file("cmeel.prefix/share")))
    if not (share / _PANDA_URDF).is_file():
        raise UserError(f"example-robot-data is installed but {share / _PANDA_URDF} is missing")
    return share


@functools.lru_cache(maxsize=1)
def panda_urdf_text() -> str:
    """The Panda URDF with every `package://` path made absolute."""
    share = _share_directory()
    text = (share / _PANDA_URDF).read_text()
    return text.replace("package://", f"{share}{os.sep}")


def panda_urdf_path() -> str:
    """A file holding `panda_urdf_text()`, for loaders that need a path (PyBullet, rerun).

    Not cached: the file lives in the temp directory, which can be cleaned (or, in tests,
    changed) under a running process; `text_file` writes it again when it is gone."""
    return text_file("panda", panda_urdf_text())
