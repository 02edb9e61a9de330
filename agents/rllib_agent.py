"""A trained RLlib policy behind the shared ``reset`` / ``act`` interface.

.. warning::
   RLlib checkpoints hold pickled Python objects (``class_and_ctor_args.pkl``,
   ``module_state.pkl``): loading one can run arbitrary code. Load only checkpoints
   you trust (ones you trained yourself). :class:`RLlibAgent` loads only the folder
   it is given; it never downloads anything.

:class:`RLlibAgent` loads the RLModules of a checkpoint (``baselines.rllib_train``
writes them: one module per agent, ``"ego"`` and ``"opponent"``, or one ``"shared"``
module for both) with ``MultiRLModule.from_checkpoint``, in this process: no Ray
session is started, and the agent plays wherever the other agents play
(``gtp-udrive simulate``, the tournament's workers). Each role plays its own module
(``info["agent"]`` names the role); a shared module gets the one-hot role appended to
the observation (ego = (1, 0), opponent = (0, 1)), as it was trained.

The observation given to :meth:`RLlibAgent.act` is the environment's observation for
that agent (the 16-vector of the card), unfiltered: the trainer adds no observation
connector, so the module sees what the env gives.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from agents.sb3_agent import ROLE_INDICATOR

CHECKPOINT_FILE = "rllib_checkpoint.json"
"""The file RLlib writes at the root of an Algorithm checkpoint."""
MODULES_SUBDIR = Path("learner_group", "learner", "rl_module")
"""The MultiRLModule inside an Algorithm checkpoint."""
RUN_CHECKPOINT = "checkpoint"
"""The final checkpoint inside a ``baselines.rllib_train`` run folder."""


def modules_dir(path: str | os.PathLike) -> Path:
    """The MultiRLModule (or single RLModule) folder of a checkpoint.

    Args:
        path: a ``baselines.rllib_train`` run folder (its ``checkpoint/``), an Algorithm
            checkpoint (``rllib_checkpoint.json``), its ``learner_group/learner/rl_module``
            folder, or one module's folder inside it.

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: ``path`` is not an RLlib checkpoint folder.
    """
    path = Path(path).expanduser().resolve()
    if not path.exists():
        raise FileNotFoundError(f"RLlib checkpoint folder not found: {path}")
    if not path.is_dir():
        raise ValueError(f"{path}: an RLlib checkpoint is a folder, not a file")
    for root in (path / RUN_CHECKPOINT, path):
        if (root / CHECKPOINT_FILE).is_file() and (root / MODULES_SUBDIR).is_dir():
            return root / MODULES_SUBDIR
    if (path / "class_and_ctor_args.pkl").is_file() and (path / "metadata.json").is_file():
        return path
    raise ValueError(
        f"{path}: not an RLlib checkpoint; expected a run folder of gtp-udrive train "
        f"--backend rllib, an Algorithm checkpoint (with {CHECKPOINT_FILE}) or its "
        f"{MODULES_SUBDIR.as_posix()} folder"
    )


class RLlibAgent:
    """Plays the RLModules of an RLlib checkpoint (module docstring).

    Args:
        checkpoint: a run folder, an Algorithm checkpoint or a module folder
            (:func:`modules_dir`). Checkpoints are pickles: trust them first.
        policy: the module id to play in every role (None: the role's own module,
            ``"ego"`` / ``"opponent"``, else ``"shared"``, else the only module).
        deterministic: act with the distribution's mode (True, the default) or sample.

    Raises:
        FileNotFoundError: ``checkpoint`` does not exist.
        ValueError: not an RLlib checkpoint, ``policy`` not one of its modules, or
            ``deterministic`` not a bool.
    """

    def __init__(
        self,
        checkpoint: str | os.PathLike,
        policy: str | None = None,
        deterministic: bool = True,
    ) -> None:
        import torch
        from ray.rllib.core.rl_module.multi_rl_module import MultiRLModule
        from ray.rllib.core.rl_module.rl_module import RLModule

        from gtp_env.envs.observation import OBS_DIM

        if not isinstance(deterministic, bool | np.bool_):
            raise ValueError(f"deterministic must be True or False, got {deterministic!r}")
        self.path = modules_dir(checkpoint)
        loaded = RLModule.from_checkpoint(self.path)
        if isinstance(loaded, MultiRLModule):
            self.modules = {mid: loaded[mid] for mid in loaded.keys()}
        else:
            self.modules = {self.path.name: loaded}
        if policy is not None and policy not in self.modules:
            raise ValueError(
                f"policy {policy!r} is not a module of {self.path}; it has {sorted(self.modules)}"
            )
        self.policy = policy
        self.deterministic = bool(deterministic)
        for module in self.modules.values():
            module.eval()
        first = next(iter(self.modules.values()))
        self.observation_space = first.observation_space
        self.action_space = first.action_space
        self.discrete = hasattr(self.action_space, "n")
        self.role_indicator = {
            mid: m.observation_space.shape[0] == OBS_DIM + len(ROLE_INDICATOR)
            for mid, m in self.modules.items()
        }
        self._torch = torch
        self._generator = torch.Generator().manual_seed(0)

    @property
    def action_type(self) -> str:
        """``"discrete"`` (a lattice index) or ``"continuous"``."""
        return "discrete" if self.discrete else "continuous"

    def module_for(self, role: str) -> str:
        """The module id that plays ``role`` (``"ego"`` or ``"opponent"``).

        Raises:
            ValueError: no module fits the role (name the module with ``policy=``).
        """
        if self.policy is not None:
            return self.policy
        for mid in (role, "shared"):
            if mid in self.modules:
                return mid
        if len(self.modules) == 1:
            return next(iter(self.modules))
        raise ValueError(
            f"{self.path} has modules {sorted(self.modules)}, none for the {role!r} role; "
            "name one with policy="
        )

    def reset(self, seed: int | None = None) -> None:
        """Seed the action sampling (only used with ``deterministic=False``)."""
        if seed is not None:
            self._generator.manual_seed(int(seed))

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> Any:
        """The module's action for this agent's observation (an int for discrete modules)."""
        torch = self._torch
        role = (info or {}).get("agent", "ego")
        mid = self.module_for(role)
        obs = np.asarray(observation, dtype=np.float32).reshape(-1)
        if self.role_indicator[mid]:
            if role not in ROLE_INDICATOR:
                raise ValueError(
                    f"info['agent'] must be one of {list(ROLE_INDICATOR)} for a shared module, "
                    f"got {role!r}"
                )
            obs = np.concatenate([obs, np.asarray(ROLE_INDICATOR[role], np.float32)])
        module = self.modules[mid]
        with torch.no_grad():
            out = module.forward_inference({"obs": torch.from_numpy(obs)[None]})
            dist = module.get_inference_action_dist_cls().from_logits(out["action_dist_inputs"])
            if self.deterministic:
                action = dist.to_deterministic().sample()
            else:
                action = self._sample(dist)
        action = action.numpy()[0]
        if self.discrete:
            return int(action)
        # the mean of a Gaussian policy may leave the box: clip as RLlib's trainer did
        return np.clip(action, self.action_space.low, self.action_space.high).astype(np.float32)

    def _sample(self, dist: Any) -> Any:
        """One sample of ``dist`` drawn from this agent's own generator (reproducible)."""
        torch = self._torch
        inner = getattr(dist, "_dist", None)
        if isinstance(inner, torch.distributions.Normal):
            noise = torch.randn(inner.loc.shape, generator=self._generator)
            return inner.loc + inner.scale * noise
        if isinstance(inner, torch.distributions.Categorical):
            return torch.multinomial(inner.probs, 1, generator=self._generator)[:, 0]
        return dist.sample()

    def __repr__(self) -> str:
        return f"RLlibAgent({str(self.path)!r}, modules={sorted(self.modules)})"
