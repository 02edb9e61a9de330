"""Checks of the output folders the command-line tools write to, before any work is done."""

from __future__ import annotations

import os
from pathlib import Path


def check_out_dir(out: str | os.PathLike, option: str = "--out") -> Path:
    """``out`` as a Path that can be (or is) a folder.

    Raises:
        ValueError: ``out``, or its nearest existing parent, is not a folder (the message
            names ``option``).
    """
    out = Path(out)
    for p in (out, *out.parents):
        if p.exists():
            if not p.is_dir():
                what = (
                    "exists and is not a folder"
                    if p == out
                    else f"cannot be created: its parent {str(p)!r} is not a folder"
                )
                raise ValueError(
                    f"output folder ({option}) {str(out)!r} {what}; expected a folder "
                    "(existing or new)"
                )
            break
    return out
