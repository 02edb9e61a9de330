"""The one agent resolver: a command-line name -> a picklable agent spec -> an agent.

``gtp-udrive simulate``, ``gtp-udrive evaluate`` (the tournament) and anything else
that takes an agent by name resolve it here. A name is one of:

- a registered agent (:func:`registered_names`: the ``gtp_env.agents`` entry points,
  :data:`agents.registry.AGENTS`), built by name alone;
- a shipped model (:data:`MODEL_ALIASES`): ``ppo``, ``sac``, ``ppo_gtp``, ...; the
  file is ``<algo>_<mode>_...zip`` in :func:`models_dir` for the role and the mode;
- a shipped RLlib policy (:data:`RLLIB_ALIASES`): ``rllib_independent``, ``rllib_shared``;
- a stable-baselines3 model file: ``path/to/model.zip`` or ``label=path/to/model.zip``;
- an RLlib checkpoint folder (:class:`agents.rllib_agent.RLlibAgent`: a run folder of
  ``gtp-udrive train --backend rllib``, an Algorithm checkpoint or its module folder):
  ``rllib:path/to/folder``, ``label=path/to/folder`` or just the folder's path.
  Model files and checkpoints are pickles: only load files you trust.

:func:`resolve_agent` turns the name into a spec ``{"label", "kind", "name" | "path"}``
(plain data, so it crosses process boundaries and lands in a run's metadata);
:func:`build_agent` turns the spec into the agent. A shipped model's spec also lists
every training seed's model shipped beside it (``"training_seeds"``,
:func:`training_seed_models`); :func:`at_training_seed` picks one of them.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

MODE_SHORT = {"one_shot": "oneshot", "receding": "receding"}
"""Environment mode -> the mode's part of a shipped model's file name."""

MODEL_ALIASES: dict[str, dict[str, str]] = {
    "ppo": {"ego": "ppo_{mode}_vs_nominal", "opponent": "ppo_{mode}_selfplay"},
    "sac": {"ego": "sac_{mode}_vs_nominal", "opponent": "sac_{mode}_selfplay"},
    "ppo_gtp": {"ego": "ppo_{mode}_vs_gtp"},
    "sac_gtp": {"ego": "sac_{mode}_vs_gtp"},
    "ppo_selfplay": {"ego": "ppo_{mode}_selfplay", "opponent": "ppo_{mode}_selfplay"},
    "sac_selfplay": {"ego": "sac_{mode}_selfplay", "opponent": "sac_{mode}_selfplay"},
    "dqn": {"ego": "dqn_{mode}_vs_nominal"},
    "dqn_gtp": {"ego": "dqn_{mode}_vs_gtp"},
    "dqn_gtp_capped": {"ego": "dqn_{mode}_vs_gtp_capped"},
    "dqn_gtp_shielded": {"ego": "dqn_{mode}_vs_gtp_shielded"},
    "qnet_gtp": {"ego": "qnet_{mode}_vs_gtp_shielded"},
    "ppo_population": {"ego": "ppo_{mode}_population"},
    "dqn_population": {"ego": "dqn_{mode}_population_shielded"},
    "qnet_population": {"ego": "qnet_{mode}_population"},
}
"""Shipped-model names: role -> file stem in :func:`models_dir` (``{mode}``: ``oneshot`` or
``receding``). As ego, ``ppo`` and ``sac`` were trained against ``nominal``; as opponent
they are the self-play model of the same algorithm, since an ego policy drives the
left-turn route only. ``ppo_population`` was trained against the opponent mixture
(:mod:`agents.mixture`, one-shot only); ``dqn_gtp`` against ``gtp`` on a finer lattice
(one-shot only; the model carries its lattice, :attr:`agents.SB3Agent.lattice_spec`);
``dqn_gtp_capped`` likewise with the ``log_capped`` reward and a lattice with GTP-UDrive's
end point (``configs/baselines/dqn_capped.yml``); ``dqn_gtp_shielded`` is that model with a
learned safety critic (:mod:`agents.safety`, :mod:`baselines.safety_critic`);
``qnet_gtp`` is a DQN model of that lattice whose Q-network was fitted offline on every
strategy's payoff against ``gtp`` in payoff tables (:mod:`baselines.table_qnet`), with the
same critic (one-shot only); ``dqn_population`` the same learner as ``dqn_gtp_shielded``
against the opponent mixture on a lattice with waits, shielded by a critic of every
member's unsafe strategies for both cars; ``qnet_population`` a Q-network of that lattice
fitted on the worst member's payoff of every strategy (:mod:`baselines.table_worst`), no
critic (one-shot only)."""

RLLIB_ALIASES: dict[str, str] = {
    "rllib_independent": "rllib_{mode}_independent",
    "rllib_shared": "rllib_{mode}_shared",
}
"""Shipped RLlib policies: name -> module folder in :func:`models_dir` (receding only). The
same folder serves both roles: :class:`agents.rllib_agent.RLlibAgent` plays each role with
its own module, so ``rllib_independent`` drives the ego with the pair's ``"ego"`` module and
the opponent with its ``"opponent"`` module; ``rllib_shared`` drives both with its one
``"shared"`` module (self-play)."""

MODELS_ENV = "GTP_UDRIVE_MODELS"
"""Environment variable naming a folder that replaces the shipped models."""

SHIPPED_MODELS = "agents.models"
"""Data package of the shipped models (``pyproject.toml`` maps the repository's
``models/`` folder onto it, for the editable install and the wheel alike)."""

MODEL_AGENT = "sb3"
"""The registered agent that needs a model file: it is given by path, never by name."""
CHECKPOINT_AGENT = "rllib"
"""The registered agent that needs an RLlib checkpoint folder: given by path, never by name."""
RLLIB_PREFIX = "rllib:"
"""Prefix of an RLlib checkpoint folder in an agent name (``rllib:runs/my_run``)."""
SEEDS_SUBDIR = "seeds"
"""Subfolder of a shipped model's record folder (``models/<stem>/``) holding every training
seed's final model: ``seed<k>.zip`` (stable-baselines3) or ``seed<k>/`` (an RLlib module
folder). The shipped model itself is the median seed's (``baselines.seeds``)."""


def models_dir() -> Path:
    """Folder of the shipped models: ``$GTP_UDRIVE_MODELS``, else the installed
    :data:`SHIPPED_MODELS` data package (the repository's ``models/``)."""
    override = os.environ.get(MODELS_ENV)
    return Path(override) if override else Path(resources.files(SHIPPED_MODELS))


def registered_names() -> list[str]:
    """Registered agents buildable by name alone (:data:`MODEL_AGENT` and
    :data:`CHECKPOINT_AGENT` need a path)."""
    from gtp_env.registry import registered_agents

    return [n for n in registered_agents() if n not in (MODEL_AGENT, CHECKPOINT_AGENT)]


def checkpoint_label(path: str | os.PathLike) -> str:
    """The label of an RLlib checkpoint folder: its name, or its run folder's name for a run's
    final ``checkpoint/``."""
    p = Path(path).expanduser().resolve()
    return p.parent.name if p.name == "checkpoint" else p.name


def training_seed_models(folder: str | os.PathLike) -> list[dict[str, Any]]:
    """Every training seed's model shipped in ``folder/seeds/`` (:data:`SEEDS_SUBDIR`), by
    seed: ``[{"seed": k, "path": ...}, ...]`` (empty when the folder has none).

    Raises:
        ValueError: a file or folder there not named ``seed<k>.zip`` / ``seed<k>/``.
    """
    seeds_dir = Path(folder) / SEEDS_SUBDIR
    if not seeds_dir.is_dir():
        return []
    found = []
    for entry in seeds_dir.iterdir():
        stem = entry.name.removesuffix(".zip") if entry.is_file() else entry.name
        number = stem.removeprefix("seed")
        if not (stem.startswith("seed") and number.isdigit()):
            raise ValueError(
                f"{entry}: expected training seed models named seed<k>.zip or seed<k>/ in "
                f"{seeds_dir}"
            )
        found.append({"seed": int(number), "path": str(entry.resolve())})
    return sorted(found, key=lambda m: m["seed"])


def at_training_seed(spec: Mapping[str, Any], index: int) -> dict[str, Any]:
    """The spec of ``spec``'s ``index``-th training seed (by seed number) when it ships
    several (:func:`training_seed_models`), else ``spec`` unchanged.

    Raises:
        ValueError: ``spec`` has training seeds but fewer than ``index + 1``.
    """
    seeds = spec.get("training_seeds") or []
    if not seeds:
        return dict(spec)
    if not 0 <= index < len(seeds):
        raise ValueError(
            f"agent {spec['label']!r} ships {len(seeds)} training seeds "
            f"({[m['seed'] for m in seeds]}); training seed number {index + 1} was asked for"
        )
    return {**spec, "path": seeds[index]["path"], "training_seed": seeds[index]["seed"]}


def names_help() -> str:
    """The names :func:`resolve_agent` accepts, as a sentence for ``--help``."""
    return (
        f"a registered agent ({', '.join(registered_names())}), a shipped model "
        f"({', '.join([*MODEL_ALIASES, *RLLIB_ALIASES])}), the path of a stable-baselines3 model file, e.g. "
        "my_model.zip or label=my_model.zip, or an RLlib checkpoint folder, e.g. "
        "rllib:runs/my_run or label=runs/my_run (pickles: load only files you trust)"
    )


def resolve_agent(text: str, role: str, mode: str) -> dict[str, Any]:
    """A picklable agent spec ``{"label", "kind", "name" | "path"}`` from a command-line name.

    ``kind`` is ``"registered"``, ``"model"`` (an SB3 file) or ``"rllib"`` (a checkpoint
    folder). Registered names and aliases win over a folder of the same name. A shipped
    model's spec adds ``"training_seeds"`` (:func:`training_seed_models`; empty when only
    the shipped seed is there).

    Args:
        text: a registered name, a shipped-model alias, ``path.zip``, ``label=path.zip``, or
            an RLlib checkpoint folder: ``rllib:folder``, ``label=folder``, ``folder``.
        role: ``"ego"`` or ``"opponent"`` (which shipped model an alias means).
        mode: ``"one_shot"`` or ``"receding"`` (which shipped model an alias means).

    Raises:
        ValueError: unknown name, or a shipped model missing for this role and mode.
    """
    text = text.strip()
    label, _, path = text.partition("=")
    if path:
        if path.startswith(RLLIB_PREFIX) or Path(path).is_dir():
            return _rllib_spec(path.removeprefix(RLLIB_PREFIX), label)
        return {"label": label, "kind": "model", "path": str(Path(path).resolve())}
    if text.startswith(RLLIB_PREFIX):
        return _rllib_spec(text.removeprefix(RLLIB_PREFIX))
    if text.endswith(".zip"):
        return {"label": Path(text).stem, "kind": "model", "path": str(Path(text).resolve())}
    if text in MODEL_ALIASES:
        stem = MODEL_ALIASES[text].get(role)
        if stem is None:
            raise ValueError(
                f"{text!r} has no shipped model for the {role} role; use label=path.zip"
            )
        file = models_dir() / (stem.format(mode=MODE_SHORT[mode]) + ".zip")
        if not file.is_file():
            raise ValueError(
                f"{text!r} as {role} in {mode} mode needs {file}, which does not exist"
            )
        seeds = training_seed_models(file.with_suffix(""))
        return {"label": text, "kind": "model", "path": str(file), "training_seeds": seeds}
    if text in RLLIB_ALIASES:
        folder = models_dir() / RLLIB_ALIASES[text].format(mode=MODE_SHORT[mode])
        if not folder.is_dir():
            raise ValueError(f"{text!r} in {mode} mode needs {folder}, which does not exist")
        return {**_rllib_spec(str(folder), text), "training_seeds": training_seed_models(folder)}
    if text == MODEL_AGENT:
        raise ValueError(
            f"agent {MODEL_AGENT!r} needs a model file: give the model as path/to/model.zip or "
            "label=path/to/model.zip (or a shipped model name)"
        )
    if text == CHECKPOINT_AGENT:
        raise ValueError(
            f"agent {CHECKPOINT_AGENT!r} needs a checkpoint folder: give it as "
            "rllib:path/to/folder or label=path/to/folder"
        )
    names = registered_names()
    if text in names:
        return {"label": text, "kind": "registered", "name": text}
    if text and Path(text).is_dir():
        return _rllib_spec(text)
    raise ValueError(
        f"unknown agent {text!r}: expected a registered agent {names}, a shipped "
        f"model {sorted([*MODEL_ALIASES, *RLLIB_ALIASES])}, a .zip path, label=path.zip, or an RLlib "
        "checkpoint folder (rllib:folder)"
    )


def _rllib_spec(folder: str, label: str | None = None) -> dict[str, Any]:
    """The spec of an RLlib checkpoint folder (label: :func:`checkpoint_label`)."""
    if not folder:
        raise ValueError("an RLlib checkpoint needs its folder: rllib:path/to/folder")
    label = label or checkpoint_label(folder)
    return {"label": label, "kind": "rllib", "path": str(Path(folder).resolve())}


def build_agent(spec: Mapping[str, Any], **gtp_kwargs: Any) -> Any:
    """The agent of a :func:`resolve_agent` spec.

    Args:
        spec: the spec.
        **gtp_kwargs: options of the ``gtp`` agent (e.g. ``budget_ms``); ignored by the others.

    Raises:
        FileNotFoundError: a model file or checkpoint folder does not exist.
        ValueError: a bad model file, checkpoint or option.
    """
    if spec["kind"] == "rllib":
        from agents.rllib_agent import RLlibAgent

        return RLlibAgent(spec["path"])
    if spec["kind"] == "model":
        from agents.sb3_agent import SB3Agent

        return SB3Agent(spec["path"])
    from gtp_env.registry import make_agent

    if spec["name"] == "gtp":
        return make_agent("gtp", **gtp_kwargs)
    return make_agent(spec["name"])
