"""A training run's folder: its unique name, and the records written into it.

A run folder ``<out>/<run name>[_<k>]`` (:func:`make_run_dir`) holds, besides what
the learner writes, the run's arguments with a command to reproduce it
(:func:`reproduce_command`), its merged hyper-parameters and ``summary.json``
(:func:`versions` of the libraries), each written atomically (:func:`write_yaml`,
:func:`write_json`).
"""

from __future__ import annotations

import json
import platform
import shlex
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gtp_env.io import atomic_path


def make_run_dir(out_dir: Path, name: str) -> Path:
    """A new folder ``out_dir/name``, or ``out_dir/name_<k>`` with the first free ``k``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    path, k = out_dir / name, 1
    while path.exists():
        path, k = out_dir / f"{name}_{k}", k + 1
    path.mkdir(parents=True)
    return path


def plain(x: Any) -> Any:
    """YAML/JSON-safe copy (paths as strings, tuples as lists, numpy scalars as Python)."""
    if isinstance(x, Mapping):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [plain(v) for v in x]
    if isinstance(x, Path):
        return str(x)
    if isinstance(x, np.generic):
        return x.item()
    return x


def write_yaml(path: Path, data: Mapping[str, Any]) -> None:
    """``data`` (:func:`plain`) as YAML, in the given key order, atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(yaml.safe_dump(plain(data), sort_keys=False))


def write_json(path: Path, data: Mapping[str, Any]) -> None:
    """``data`` (:func:`plain`) as indented JSON, atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(json.dumps(plain(data), indent=2) + "\n")


REPRODUCED = (
    ("--algo", "algo"),
    ("--env", "env_id"),
    ("--opponent", "opponent"),
    ("--timesteps", "timesteps"),
    ("--seed", "seed"),
    ("--out", "out_dir"),
    ("--n-envs", "n_envs"),
)
"""Options of :func:`reproduce_command` and the ``args.yml`` entry each one takes."""
REPRODUCED_IF_SET = (("--config", "config"), ("--resume", "resume"), ("--vec-env", "vec_env"))
"""Options of :func:`reproduce_command` given only when their entry is set."""


def reproduce_command(args: Mapping[str, Any]) -> str:
    """A ``gtp-udrive train`` command that reruns a run with these arguments (the
    entries of ``args.yml``)."""
    cmd = ["gtp-udrive", "train"]
    for option, key in REPRODUCED:
        cmd += [option, str(args[key])]
    for option, key in REPRODUCED_IF_SET:
        if args.get(key):
            cmd += [option, str(args[key])]
    return shlex.join(cmd)


def versions() -> dict[str, str]:
    """The Python version and those of the libraries a run depends on."""
    from importlib import metadata

    out = {"python": platform.python_version()}
    for dist in ("stable_baselines3", "torch", "gymnasium", "pettingzoo", "numpy", "gtp-udrive"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = "not installed"
    return out
