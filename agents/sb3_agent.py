"""A trained stable-baselines3 policy behind the shared ``reset`` / ``act`` interface.

.. warning::
   SB3 model files (``.zip``) hold pickled Python objects: loading one can run
   arbitrary code. Load only files you trust (the ones shipped in ``models/``,
   or ones you trained yourself). :class:`SB3Agent` loads only the path it is
   given; it never downloads anything.

The observation given to :meth:`SB3Agent.act` is the environment's
observation for that agent (the 16-vector of the card). A parameter-sharing
self-play policy (:mod:`baselines.selfplay`) was trained on that vector plus
the one-hot role (``ego`` = (1, 0), ``opponent`` = (0, 1)); the agent appends
it from ``info["agent"]`` when the model's observation space asks for it. A policy
trained with residual actions (:mod:`agents.residual`; the model's ``action_residual``)
is played as a correction around the nominal strategy of ``info["scene"]``, one trained
through a no-wait band (:mod:`agents.wait_band`; the model's ``no_wait_band``) through
the same band. A discrete
model trained on another lattice than the default (the config's ``env_kwargs: {lattice:
...}``; the model's ``lattice``) says so in :attr:`SB3Agent.lattice_spec`, which the
evaluation code passes to the environment (:func:`gtp_env.envs.lattice.players_lattice`).
A DQN with a safety critic (:mod:`agents.safety`; the model's ``safety_critic``) plays
the best row by its Q-values among the rows the critic does not refuse, and the critic's
fallback (:mod:`agents.fallback`) where it refuses every row; a model-based fallback
reads ``info["scene"]`` there.
"""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

ROLE_INDICATOR = {"ego": (1.0, 0.0), "opponent": (0.0, 1.0)}
"""One-hot role appended for self-play (parameter-sharing) models."""

_POLICY_MODULES = {
    "stable_baselines3.sac.policies": "SAC",
    "stable_baselines3.td3.policies": "TD3",
    "stable_baselines3.dqn.policies": "DQN",
    "stable_baselines3.common.policies": "PPO",
}


def detect_algo(path: str | os.PathLike) -> str:
    """The SB3 algorithm that saved ``path``, from the policy class named in the zip's
    ``data`` entry (``ActorCriticPolicy`` is taken as PPO; pass ``algo="A2C"`` for A2C).

    Raises:
        ValueError: not an SB3 model file, or an unknown policy module.
    """
    try:
        with zipfile.ZipFile(path) as zf:
            data = json.loads(zf.read("data"))
        module = data["policy_class"]["__module__"]
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as err:
        raise ValueError(f"{path}: not a stable-baselines3 model file ({err})") from err
    if module not in _POLICY_MODULES:
        raise ValueError(f"{path}: unknown policy module {module!r}; pass algo= explicitly")
    return _POLICY_MODULES[module]


def check_saved_by(
    path: str | os.PathLike, algo: str, *, label: str | None = None, saved_by: str | None = None
) -> None:
    """Refuse ``algo`` unless it is the algorithm that saved ``path`` (an A2C file reads as
    PPO: both save ``ActorCriticPolicy``).

    Args:
        label: how the message names the file (default: its path).
        saved_by: :func:`detect_algo` of ``path``, if already read.

    Raises:
        ValueError: another algorithm saved it, or it is not a stable-baselines3 model file.
    """
    saved_by = saved_by or detect_algo(path)
    algo = algo.upper()
    if algo != saved_by and {algo, saved_by} != {"A2C", "PPO"}:
        raise ValueError(f"{label or path} was saved by {saved_by}, not {algo}")


class SB3Agent:
    """Plays a saved stable-baselines3 model.

    Args:
        path: the model file (``.zip``). Model files are pickles: trust them first.
        algo: ``"PPO"``, ``"SAC"``, ``"DQN"``, ... (None: read from the file).
        deterministic: act with the policy's mode (True, the default) or sample.
        device: torch device of the policy.
        fallback: for a model with a safety critic, play this fallback
            (:data:`agents.fallback.FALLBACKS`) instead of the one saved with the critic
            (None: the saved one, ``"min_p"`` for models saved before the field).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: not a stable-baselines3 model, ``algo`` unknown or not the one that
            saved it, ``deterministic`` not a bool, an unknown ``fallback`` or one given
            for a model without a safety critic.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        algo: str | None = None,
        deterministic: bool = True,
        device: str = "cpu",
        fallback: str | None = None,
    ) -> None:
        import stable_baselines3
        from stable_baselines3.common.base_class import BaseAlgorithm

        from gtp_env.envs.observation import OBS_DIM

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"SB3 model file not found: {self.path}")
        if not isinstance(deterministic, bool | np.bool_):
            raise ValueError(f"deterministic must be True or False, got {deterministic!r}")
        saved_by = detect_algo(self.path)
        self.algo = saved_by if algo is None else str(algo).upper()
        cls = getattr(stable_baselines3, self.algo, None)
        if not (isinstance(cls, type) and issubclass(cls, BaseAlgorithm)):
            raise ValueError(f"algo must name a stable-baselines3 algorithm, got {algo!r}")
        check_saved_by(self.path, self.algo, saved_by=saved_by)
        self.model = cls.load(self.path, device=device)
        self.deterministic = bool(deterministic)
        self.observation_space = self.model.observation_space
        self.action_space = self.model.action_space
        self.discrete = hasattr(self.action_space, "n")
        self.role_indicator = self.observation_space.shape[0] == OBS_DIM + len(ROLE_INDICATOR)
        from agents.residual import ResidualAction

        # a policy trained on corrections around the nominal strategy (baselines.train)
        self.residual = ResidualAction.from_spec(getattr(self.model, "action_residual", None))
        # a policy trained through a no-wait band on its wait action (agents.wait_band)
        self.no_wait_band = getattr(self.model, "no_wait_band", None)
        from gtp_env.envs.lattice import agent_spec

        # the lattice a discrete policy's actions index, as trained (None: the default); a
        # model is trained as the ego, so its ego part
        self.lattice_spec = (
            agent_spec(getattr(self.model, "lattice", None), "ego") if self.discrete else None
        )
        from agents.safety import SafetyCritic

        # a DQN shielded by a learned safety critic (baselines.safety_critic)
        self.safety = SafetyCritic.from_spec(getattr(self.model, "safety_critic", None))
        if self.safety is not None and (
            self.algo != "DQN" or self.safety.n_rows != self.action_space.n
        ):
            raise ValueError(
                f"{self.path}: a safety critic of {self.safety.n_rows} rows shields a DQN of "
                f"as many actions, not a {self.algo} with action space {self.action_space}"
            )
        if fallback is not None:
            if self.safety is None:
                raise ValueError(f"{self.path}: fallback={fallback!r} needs a safety critic")
            import dataclasses

            self.safety = dataclasses.replace(self.safety, fallback=fallback)  # checks it

    @property
    def action_type(self) -> str:
        """``"discrete"`` (a lattice index) or ``"continuous"``."""
        return "discrete" if self.discrete else "continuous"

    def reset(self, seed: int | None = None) -> None:
        """Seed torch's sampling (only used with ``deterministic=False``)."""
        if seed is not None and not self.deterministic:
            self.model.set_random_seed(seed)

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """The model's action for this agent's observation (an int for discrete models)."""
        obs = np.asarray(observation, dtype=np.float32)
        if self.role_indicator:
            role = (info or {}).get("agent", "ego")
            if role not in ROLE_INDICATOR:
                raise ValueError(
                    f"info['agent'] must be one of {list(ROLE_INDICATOR)} for a self-play "
                    f"model, got {role!r}"
                )
            obs = np.concatenate([obs, np.asarray(ROLE_INDICATOR[role], np.float32)])
        if self.safety is not None:  # greedy under the shield, sampled or not
            return self._shielded(obs, info)
        action, _ = self.model.predict(obs, deterministic=self.deterministic)
        if self.discrete:
            return int(np.asarray(action).reshape(()))
        if self.residual is not None:
            return self.residual.apply(action, info)
        if self.no_wait_band is not None:
            from agents.wait_band import apply_band

            return apply_band(np.asarray(action).reshape(-1), self.no_wait_band)
        return np.asarray(action, dtype=np.float32).reshape(-1)

    @property
    def needs_scene(self) -> bool:
        """Whether :meth:`act` may read ``info["scene"]`` (a scene-based fallback)."""
        from agents.fallback import SCENE_FALLBACKS

        return self.safety is not None and self.safety.fallback in SCENE_FALLBACKS

    def _shielded(self, obs: np.ndarray, info: dict[str, Any] | None) -> int:
        """The best row by the DQN's Q-values that the safety critic does not refuse, and
        its fallback where it refuses every row."""
        import torch

        from agents.fallback import MIN_P, fallback_row
        from agents.safety import shielded_rows

        with torch.no_grad():
            q = self.model.q_net(torch.as_tensor(obs[None], dtype=torch.float32)).numpy()[0]
        p = self.safety.unsafe_probability(obs)
        if self.safety.fallback == MIN_P or not self.safety.refuses_all(p):
            return int(shielded_rows(q, p, self.safety.threshold, self.safety.penalty))
        scene = (info or {}).get("scene")
        if scene is None:
            raise ValueError(
                f"{self.path}: the {self.safety.fallback!r} fallback needs info['scene'] "
                "(the env's scene of this observation)"
            )
        return fallback_row(self.safety.fallback, p, scene, self._lattice(scene))

    def _lattice(self, scene: Any) -> np.ndarray:
        """The model's lattice rows (K, 6) in ``scene``'s scenario, strategy units (built
        when a fallback needs them: a few scenes in 10,000)."""
        from gtp_env.envs.lattice import build_lattice

        return build_lattice(scene.config, "ego", self.lattice_spec)

    def __repr__(self) -> str:
        return f"SB3Agent({str(self.path)!r}, algo={self.algo!r})"
