"""Files a DEM run writes: atomic netCDF and JSON, and the check of an output path before work.

Every writer goes through :func:`seisliq._io.atomic_write` (a temporary file beside the target,
then ``os.replace``): a run killed while writing never leaves a half-written file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .._io import atomic_write
from ..grids import cf

__all__ = ["check_output_path", "write_json", "write_netcdf"]


def check_output_path(path: str | Path, what: str) -> Path:
    """Refuse, before any work, an output path that cannot be written.

    Parameters
    ----------
    path : path   the file to be written (it may exist: it is replaced)
    what : str    the name of the input in the messages, e.g. ``"-o/--output"``

    Raises
    ------
    IsADirectoryError, FileNotFoundError, NotADirectoryError, PermissionError
        (``OSError`` subclasses) with a one-line message naming ``what``.
    """
    path = Path(path)
    if path.is_dir():
        raise IsADirectoryError(f"{what}: {path} is a directory; give a file name")
    parent = path.parent
    if not parent.exists():
        raise FileNotFoundError(f"{what}: the folder {parent} of {path} does not exist")
    if not parent.is_dir():
        raise NotADirectoryError(f"{what}: {parent} (the folder of {path}) is not a directory")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(f"{what}: the folder {parent} of {path} is not writable")
    if path.exists() and not os.access(path, os.W_OK):
        raise PermissionError(f"{what}: {path} exists and is not writable")
    return path


def write_netcdf(ds, path: str | Path) -> None:
    """Write a run dataset through the one netCDF writer (:func:`seisliq.grids.cf.write_netcdf`:
    atomic, compressed), its bool attributes as 0/1 and its None attributes left out (netCDF
    has neither)."""
    clean = ds.copy()
    for k, v in list(clean.attrs.items()):
        if isinstance(v, bool):
            clean.attrs[k] = int(v)
        elif v is None:
            del clean.attrs[k]
    cf.write_netcdf(clean, path)


def write_json(summary: dict[str, Any], path: str | Path) -> None:
    """Write the summary JSON atomically; a NaN (undefined observable) is written as null."""
    clean = {
        k: (None if isinstance(v, float) and not np.isfinite(v) else v) for k, v in summary.items()
    }

    def write(tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            json.dump(clean, fh, indent=2, sort_keys=True, allow_nan=False)
            fh.write("\n")

    atomic_write(Path(path), write)
