"""PettingZoo and Gymnasium adapters over the GTP-UDrive model.

- :class:`~gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv`: the two-player
  PettingZoo ``ParallelEnv`` (agents ``"ego"`` and ``"opponent"``);
- :class:`~gtp_env.envs.single.UnprotectedLeftTurnEnv`: the Gymnasium view of the
  ego against a fixed opponent policy;
- :mod:`~gtp_env.envs.observation` (observation layout),
  :mod:`~gtp_env.envs.state` (the global state, ``env.state()``),
  :mod:`~gtp_env.envs.infos` (the full and numeric infos),
  :mod:`~gtp_env.envs.rewards` (``reward_transform``),
  :mod:`~gtp_env.envs.lattice` (discrete strategies),
  :mod:`~gtp_env.envs.actions` (action validation),
  :mod:`~gtp_env.envs.episode` (executed trajectories),
  :mod:`~gtp_env.envs.prepared` (prepared one-shot episodes),
  :mod:`~gtp_env.envs.rendering` (``render``; :mod:`~gtp_env.render.viewer` draws).
"""

from __future__ import annotations

from gtp_env.envs.lattice import build_lattice
from gtp_env.envs.observation import OBSERVATION_NAMES
from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv
from gtp_env.envs.single import ScenarioNominalPolicy, UnprotectedLeftTurnEnv

__all__ = [
    "OBSERVATION_NAMES",
    "ScenarioNominalPolicy",
    "UnprotectedLeftTurnEnv",
    "UnprotectedLeftTurnParallelEnv",
    "build_lattice",
]
