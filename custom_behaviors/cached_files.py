"""Text files that loaders need as paths (PyBullet, rerun), written once per content."""

from __future__ import annotations

import hashlib
import os
import tempfile
from pathlib import Path

# Not an importable name: a folder called like a package in the temp directory would shadow
# the package for scripts run from there.
CACHE_FOLDER = "custom-behaviors-urdf"


def text_file(prefix: str, text: str, suffix: str = ".urdf") -> str:
    """The path of a file holding `text`, in the temp directory, named by its content hash.

    Written to a per-process partial name, then renamed, so parallel processes never read a
    half-written file.
    """
    digest = hashlib.sha256(text.encode()).hexdigest()[:16]
    path = Path(tempfile.gettempdir()) / CACHE_FOLDER / f"{prefix}-{digest}{suffix}"
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        partial = path.with_suffix(f".{os.getpid()}.partial")
        partial.write_text(text)
        os.replace(partial, path)
    return str(path)
