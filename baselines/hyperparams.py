"""Training hyper-parameters: ``configs/baselines/<algo>.yml`` read the rl-baselines3-zoo way.

Each file maps Gymnasium ids to entries and has a ``default:`` entry
(:func:`load_hyperparams`); a merged entry holds the training keys of
:data:`TRAIN_KEYS`, read by :mod:`baselines.train_args`, and the keyword
arguments of the stable-baselines3 algorithm (:func:`split_hyperparams`).
"""

from __future__ import annotations

import copy
import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

CONFIG_PACKAGE = "baselines.configs"
"""Data package of the shipped hyper-parameter files (``pyproject.toml`` maps the
repository's ``configs/baselines/`` onto it, for the editable install and the wheel alike)."""
CONFIG_DIR = Path(resources.files(CONFIG_PACKAGE))
"""Default folder of the hyper-parameter files, where :data:`CONFIG_PACKAGE` is installed."""

TRAIN_KEYS = (
    "n_timesteps",
    "policy",
    "n_envs",
    "vec_env",
    "pipeline_workers",
    "reward_transform",
    "env_kwargs",
    "opponent_kwargs",
    "scene_pool",
    "eval_freq",
    "n_eval_episodes",
    "save_freq",
    "torch_threads",
    "log_std_init_per_dim",
    "action_mean_init_per_dim",
    "action_residual",
    "no_wait_band",
)
"""Keys of a hyper-parameter entry read by the training script; the others go to the algorithm."""


def opponent_key(opponent: str) -> str:
    """The name an opponent is known by in configs and run names (a model path -> its stem)."""
    return Path(opponent).stem if opponent.endswith(".zip") else opponent


def load_hyperparams(
    algo: str,
    env_id: str,
    opponent: str = "nominal",
    config: str | os.PathLike | Mapping | None = None,
) -> dict[str, Any]:
    """The hyper-parameters of one run, rl-baselines3-zoo style.

    The file (default ``configs/baselines/<algo>.yml``) maps Gymnasium ids to
    entries and has a ``default:`` entry. **[choice: hyperparams-merge]** Unlike rl-zoo, which takes
    the env's entry *instead of* the default, the env's entry is merged *over*
    ``default`` (so each entry lists only what differs). An entry may hold
    ``opponents: {<name>: {...}}``, merged last for that opponent (e.g. fewer
    timesteps against the slow ``gtp``); an env entry's ``opponents`` replaces
    the default's. A file may start from another with ``extends:`` (:func:`read_config`)
    and hold only the values it changes.

    Args:
        algo: ``"ppo"``, ``"sac"`` or ``"dqn"``.
        env_id: a Gymnasium id.
        opponent: the opponent's name (``"self"`` for self-play).
        config: a YAML path, an already-loaded mapping, or None for the default file.

    Returns:
        A flat dict: training keys (:data:`TRAIN_KEYS`) and algorithm kwargs.

    Raises:
        ValueError: no ``default`` and no entry for ``env_id``, or a malformed file.
    """
    if config is None:
        config = CONFIG_DIR / f"{algo}.yml"
    data, where = read_config(config)
    if "default" not in data and env_id not in data:
        raise ValueError(f"{where}: no entry for {env_id!r} and no 'default' entry")
    merged: dict[str, Any] = {}
    for key in ("default", env_id):
        entry = data.get(key) or {}
        if not isinstance(entry, Mapping):
            raise ValueError(f"{where}: {key} must be a mapping, got {type(entry).__name__}")
        merged.update(copy.deepcopy(dict(entry)))
    overrides = merged.pop("opponents", None) or {}
    if not isinstance(overrides, Mapping):
        raise ValueError(f"{where}: opponents must be a mapping of opponent names")
    merged.update(copy.deepcopy(dict(overrides.get(opponent_key(opponent), None) or {})))
    return merged


EXTENDS_KEY = "extends"
"""Top-level key of a hyper-parameter file naming the file it overrides (:func:`read_config`)."""


def read_config(config: str | os.PathLike | Mapping) -> tuple[dict[str, Any], str]:
    """A hyper-parameter file's entries, with the file it ``extends:`` layered under them.

    **[choice: hyperparams-extends]** ``extends: dqn.yml`` names the base file: a path
    relative to the file's folder, else (a bare name) one of the shipped files of
    :data:`CONFIG_DIR`; an already-loaded mapping's is read relative to the working
    folder, then :data:`CONFIG_DIR`. Each entry of the file (``default`` or an env id) is
    merged over the base's entry key by key, and each opponent under its ``opponents:``
    over the base's entry for that opponent; a value itself (e.g. ``policy_kwargs``,
    ``env_kwargs``) is replaced whole. Bases may extend further bases.

    Returns:
        (the merged top-level mapping, the name error messages give it).

    Raises:
        ValueError: an unreadable or malformed file, a missing base, or a cycle of bases.
    """
    chain: list[str] = []
    seen: set[str] = set()
    layers: list[dict[str, Any]] = []
    here: str | os.PathLike | Mapping | None = config
    folder = Path.cwd()
    while here is not None:
        data, where = _read_one(here)
        if not isinstance(here, Mapping):
            folder = Path(here).parent
            identity = str(Path(here).resolve())
            if identity in seen:
                raise ValueError(f"{where}: {EXTENDS_KEY} cycle ({' -> '.join([*chain, where])})")
            seen.add(identity)
        chain.append(where)
        base = data.pop(EXTENDS_KEY, None)
        layers.append(data)
        here = None if base is None else _base_path(base, folder, where)
    merged = layers.pop()
    for data in reversed(layers):  # from the deepest base up to the file itself
        merged = _layer(merged, data)
    return merged, chain[0]


def _read_one(config: str | os.PathLike | Mapping) -> tuple[dict[str, Any], str]:
    """One file's (or mapping's) top-level mapping, unmerged."""
    if isinstance(config, Mapping):
        data: Any = copy.deepcopy(dict(config))
        where = "<mapping>"
    else:
        where = str(config)
        try:
            with open(config, encoding="utf-8") as fh:
                data = yaml.safe_load(fh) or {}
        except (yaml.YAMLError, UnicodeDecodeError, IsADirectoryError) as err:
            raise ValueError(
                f"{where}: not a readable YAML file of hyper-parameters ({err})"
            ) from err
    if not isinstance(data, Mapping):
        raise ValueError(
            f"{where}: must map env ids to hyper-parameters, got {type(data).__name__}"
        )
    return dict(data), where


def _base_path(base: Any, folder: Path, where: str) -> Path:
    """The file ``extends: base`` names, from the extending file's ``folder``."""
    if not isinstance(base, str) or not base:
        raise ValueError(f"{where}: {EXTENDS_KEY} must name a YAML file, got {base!r}")
    tried = [folder / base]
    if Path(base).name == base:
        tried.append(CONFIG_DIR / base)
    for path in tried:
        if path.is_file():
            return path
    raise ValueError(
        f"{where}: {EXTENDS_KEY} {base!r} not found (looked for {', '.join(map(str, tried))})"
    )


def _layer(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    """``over``'s entries merged over ``base``'s: entry by entry, opponent by opponent."""
    out = copy.deepcopy(base)
    for key, entry in over.items():
        below = out.get(key)
        if not isinstance(entry, Mapping) or not isinstance(below, Mapping):
            out[key] = copy.deepcopy(entry)
            continue
        merged = {**below, **copy.deepcopy(dict(entry))}
        opponents, opponents_below = entry.get("opponents"), below.get("opponents")
        if isinstance(opponents, Mapping) and isinstance(opponents_below, Mapping):
            merged["opponents"] = {**opponents_below}
            for name, values in opponents.items():
                under = opponents_below.get(name)
                if isinstance(values, Mapping) and isinstance(under, Mapping):
                    merged["opponents"][name] = {**under, **copy.deepcopy(dict(values))}
                else:
                    merged["opponents"][name] = copy.deepcopy(values)
        out[key] = merged
    return out


SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
"""Algorithm keys that take rl-baselines3-zoo's ``lin_<value>``: a value decayed linearly
from ``<value>`` at the first step to 0 at the last (:func:`with_schedules`)."""


def with_schedules(algo_kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """``algo_kwargs`` with each ``lin_<value>`` of :data:`SCHEDULE_KEYS` made a
    ``stable_baselines3.common.utils.LinearSchedule`` from ``<value>`` to 0 (picklable:
    a saved model loads without this package's code).

    Raises:
        ValueError: a string of those keys that is not ``lin_`` and a finite number > 0.
    """
    from stable_baselines3.common.utils import LinearSchedule

    out = dict(algo_kwargs)
    for key in SCHEDULE_KEYS:
        value = out.get(key)
        if not isinstance(value, str):
            continue
        start = None
        if value.startswith("lin_"):
            try:
                start = float(value[4:])
            except ValueError:
                start = None
        if start is None or not (0.0 < start < float("inf")):
            raise ValueError(
                f"{key} {value!r}: expected a number or 'lin_<value>' (a linear decay from"
                f" <value> > 0 to 0, e.g. 'lin_5.0e-4')"
            )
        out[key] = LinearSchedule(start=start, end=0.0, end_fraction=1.0)
    return out


def split_hyperparams(hp: Mapping[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """(training keys, algorithm kwargs) of a merged entry."""
    train = {k: v for k, v in hp.items() if k in TRAIN_KEYS}
    algo = {k: v for k, v in hp.items() if k not in TRAIN_KEYS}
    return train, algo


def config_count(name: str, value: Any, low: int = 1, high: int | None = None) -> int:
    """``value`` as an integer in ``[low, high]`` (:func:`gtp_env.checks.check_int`), also
    taking an integral float (YAML reads ``3.0e4`` as a float); ``name`` is the option or
    config key the error message names."""
    from gtp_env.checks import check_int

    if isinstance(value, float) and value.is_integer():
        value = int(value)
    return check_int(name, value, low, high)


def config_mapping(name: str, value: Any) -> dict[str, Any]:
    """A config entry that must be a mapping of keyword arguments (None: empty)."""
    if value is None:
        return {}
    if not isinstance(value, Mapping):
        raise ValueError(f"{name} must be a mapping of keyword arguments, got {value!r}")
    return dict(value)
