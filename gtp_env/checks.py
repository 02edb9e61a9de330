"""Checks of user input shared by the tools (the CLIs, the trainer, the solver): integer
arguments and output folders, each error naming the argument and what was expected."""

from __future__ import annotations

import numbers
import os
from pathlib import Path
from typing import Any


def check_int(name: str, value: Any, low: int = 0, high: int | None = None, what: str = "") -> int:
    """``value`` as an int in ``[low, high]`` (a bool is not an integer).

    Args:
        name: how the message names the argument (e.g. ``"--chunk (chunk)"``).
        what: an explanation put in parentheses after the bound.

    Raises:
        ValueError: ``"<name> must be an integer >= <low> (<what>), got <value>"``.
    """
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Integral)
        or value < low
        or (high is not None and value > high)
    ):
        bound = f">= {low}" if high is None else f"in [{low}, {high}]"
        suffix = f" ({what})" if what else ""
        raise ValueError(f"{name} must be an integer {bound}{suffix}, got {value!r}")
    return int(value)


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
