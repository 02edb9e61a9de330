"""The wrappers of the training stack: reward transform, scene pool, monitor, role, timer.

- :class:`LogPayoff` (:func:`check_reward_transform`): the monotone reward transform
  ``-Q -> -log(1 + Q)`` (or ``log_capped``'s), the function of the env argument
  ``reward_transform`` (:mod:`gtp_env.envs.rewards`); the baselines keep it in a wrapper
  so that the Monitor below it records the raw ``-Q``;
- :class:`ScenePool`: resets drawn from a fixed list of scene seeds;
- :class:`PeriodicFlushMonitor` (:class:`PeriodicFlushWriter`): SB3's ``Monitor``
  writing its CSV to disk at most once a second (a one-shot episode is one step:
  SB3's flush per episode is a system call per step);
- :class:`RoleIndicator` (:func:`with_role_space`): the one-hot role appended to the
  ego's observation, for a self-play policy;
- :class:`ClearedSuccess`: ``info["is_success"]`` at the end of an episode (the ego cleared
  the crossing without a collision), which SB3's ``EvalCallback`` records as the
  evaluations' ``successes``;
- :class:`ResidualActionVecEnv`: the policy's action as a correction around the nominal
  strategy (:class:`agents.residual.ResidualAction`, issue 18 item 7);
- :class:`VecEnvTimer`: the wall time the learner spends waiting on the environment.

:class:`baselines.flat_vec_env.FlatVecEnv` builds the first three into one loop.
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from typing import Any

import gymnasium
import numpy as np
from stable_baselines3.common.monitor import Monitor
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper

from agents.sb3_agent import ROLE_INDICATOR
from gtp_env.envs.infos import OUTCOME_CODES
from gtp_env.envs.rewards import check_reward_transform, log_payoff, transform_reward

__all__ = [
    "ClearedSuccess",
    "LogPayoff",
    "PeriodicFlushMonitor",
    "PeriodicFlushWriter",
    "ResidualActionVecEnv",
    "RoleIndicator",
    "ScenePool",
    "VecEnvTimer",
    "check_reward_transform",
    "log_payoff",
    "transform_reward",
    "with_role_space",
]

# --------------------------------------------------------------------------- #
# Reward transform
# --------------------------------------------------------------------------- #


class LogPayoff(gymnasium.Wrapper):
    """Reward ``-Q -> -log(1 + Q)``: a monotone map of the payoff (``Q >= 0``, eq. 15).

    Rewards span about ``[-1e4, 0]`` (the penalty ``lambda max(C, 0)`` with lambda = 1e3;
    an infeasible path has C = 10)
    while the interesting differences are a few hundredths (``I_safe``,
    ``I_eff``). The log keeps both visible to a value function. With a
    deterministic opponent the one-shot game is a contextual bandit and the
    receding game with ``reward="terminal"`` pays one terminal reward, so a
    monotone transform leaves the optimal (deterministic) policy unchanged.
    A dense reward (differences of Q) is mapped by ``-sign(d) log(1 + |d|)``.
    The raw reward stays in ``info["raw_reward"]``.

    Args:
        env: the environment.
        transform: ``"log1p"`` (the above) or ``"log_capped"``
            (:func:`gtp_env.envs.rewards.log_capped_payoff`).
    """

    def __init__(self, env: gymnasium.Env, transform: str = "log1p") -> None:
        super().__init__(env)
        checked = check_reward_transform(transform)
        if checked is None:
            raise ValueError("LogPayoff needs a transform, 'log1p' or 'log_capped', got None")
        self.transform = checked

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        info["raw_reward"] = reward
        return obs, transform_reward(self.transform, reward), terminated, truncated, info


# --------------------------------------------------------------------------- #
# Scene pool
# --------------------------------------------------------------------------- #


class ScenePool(gymnasium.Wrapper):
    """Each reset starts from a scene seed of a fixed list.

    Args:
        env: the environment.
        seeds: scene seeds (``env.reset(seed=s)`` draws the initial scene from ``s``).
        cycle: go through the seeds in order (evaluation) instead of at random.
    """

    def __init__(self, env: gymnasium.Env, seeds: Iterable[int], cycle: bool = False) -> None:
        super().__init__(env)
        self.seeds = [int(s) for s in seeds]
        if not self.seeds:
            raise ValueError("ScenePool needs at least one seed")
        self.cycle = cycle
        self._rng = np.random.default_rng()
        self._next = 0

    def next_seed(self, seed: int | None = None) -> int:
        """The scene seed of the next reset (``seed`` reseeds the draw, as ``reset(seed=)``)."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
            self._next = 0
        if self.cycle:
            s = self.seeds[self._next % len(self.seeds)]
            self._next += 1
        else:
            s = self.seeds[int(self._rng.integers(len(self.seeds)))]
        return s

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        return self.env.reset(seed=self.next_seed(seed), options=options)


# --------------------------------------------------------------------------- #
# Monitor
# --------------------------------------------------------------------------- #


class PeriodicFlushWriter:
    """SB3's Monitor ``ResultsWriter`` (wrapped) flushing at most every ``seconds`` [s]
    and on close."""

    def __init__(self, writer: Any, seconds: float = 1.0) -> None:
        self._writer, self._seconds = writer, seconds
        self._flushed = time.monotonic()

    def write_row(self, epinfo: dict[str, float]) -> None:
        self._writer.logger.writerow(epinfo)
        now = time.monotonic()
        if now - self._flushed >= self._seconds:
            self._writer.file_handler.flush()
            self._flushed = now

    def close(self) -> None:
        self._writer.close()  # closing flushes


class PeriodicFlushMonitor(Monitor):
    """``stable_baselines3.common.monitor.Monitor`` whose CSV (when it has one) reaches
    the disk at most once every ``flush_seconds`` [s] and on ``close``.

    SB3's writer flushes after every episode: with one-step one-shot episodes that
    was a system call per environment step. The rows, their format and
    ``load_results`` are SB3's; a crash loses at most the last ``flush_seconds``.
    """

    def __init__(
        self,
        env: gymnasium.Env,
        filename: str | None = None,
        flush_seconds: float = 1.0,
        **kwargs: Any,
    ) -> None:
        super().__init__(env, filename, **kwargs)
        if self.results_writer is not None:
            self.results_writer = PeriodicFlushWriter(self.results_writer, flush_seconds)


# --------------------------------------------------------------------------- #
# Role indicator (self-play)
# --------------------------------------------------------------------------- #


class RoleIndicator(gymnasium.ObservationWrapper):
    """Appends the one-hot role of :data:`~agents.sb3_agent.ROLE_INDICATOR` to the ego's
    observation.

    Lets a parameter-sharing self-play policy (:mod:`baselines.selfplay`) play
    the single-agent (ego) environment.
    """

    def __init__(self, env: gymnasium.Env, role: str = "ego") -> None:
        super().__init__(env)
        self._flag = np.asarray(ROLE_INDICATOR[role], dtype=np.float32)
        self.observation_space = with_role_space(env.observation_space)

    def observation(self, observation: np.ndarray) -> np.ndarray:
        return np.concatenate([observation, self._flag]).astype(np.float32)


def with_role_space(space: gymnasium.spaces.Box) -> gymnasium.spaces.Box:
    """The observation space with the two role entries in [0, 1] appended."""
    low = np.concatenate([space.low, np.zeros(2, np.float32)])
    high = np.concatenate([space.high, np.ones(2, np.float32)])
    return gymnasium.spaces.Box(low, high, dtype=np.float32)


# --------------------------------------------------------------------------- #
# Success flag
# --------------------------------------------------------------------------- #


class ClearedSuccess(gymnasium.Wrapper):
    """At the end of each episode, ``info["is_success"]``: the ego's outcome is ``cleared``
    (it left the conflict zone, with no collision; ``info["outcome"]``, full or numeric).

    SB3's ``EvalCallback`` keeps the flag of each evaluation episode and saves the
    ``successes`` in ``evaluations.npz``: the cleared share of the learning curves
    (:func:`baselines.curves.load_curve`) and the time to quality.
    """

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        if terminated or truncated:
            info["is_success"] = cleared(info.get("outcome"))
        return obs, reward, terminated, truncated, info


def cleared(outcome: Any) -> bool:
    """Whether an ``info["outcome"]`` (a name, or its numeric code) is ``cleared``."""
    return outcome == "cleared" or (
        isinstance(outcome, int | np.integer) and int(outcome) == OUTCOME_CODES["cleared"]
    )


# --------------------------------------------------------------------------- #
# Action maps: residual actions, the no-wait band
# --------------------------------------------------------------------------- #


class _ActionMapVecEnv(VecEnvWrapper):
    """Plays each batch of policy actions as :meth:`played` maps it; refuses the pipelined
    VecEnv (its episodes are prepared ahead of the actions) with the subclass's
    ``pipelined_error``."""

    pipelined_error: str

    def __init__(self, venv: VecEnv) -> None:
        if hasattr(venv, "next_observations"):  # the mark of baselines.pipeline's VecEnv
            raise ValueError(self.pipelined_error)
        super().__init__(venv)

    def played(self, actions: np.ndarray) -> np.ndarray:
        """The env actions of the policy's ``actions`` (n_envs, 6)."""
        raise NotImplementedError

    def reset(self) -> Any:
        return self.venv.reset()

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(self.played(actions))

    def step_wait(self) -> Any:
        return self.venv.step_wait()


class ResidualActionVecEnv(_ActionMapVecEnv):
    """Plays each policy action as a correction around the anchor strategy of that env's
    scene (:meth:`agents.residual.ResidualAction.apply`, the ego's role).

    The scene is read from the envs (``get_attr("scene")``) at every step, so the VecEnv
    must step the episode whose observation the policy saw: ``flat``, ``dummy`` or
    ``subproc``, not ``pipelined`` (its episodes are prepared ahead).
    """

    pipelined_error = (
        "residual actions need a VecEnv that steps its episode in order, "
        "not the pipelined one; use vec_env 'flat'"
    )

    def __init__(self, venv: VecEnv, residual: Any) -> None:
        from agents.residual import ResidualAction

        if not isinstance(residual, ResidualAction):
            raise ValueError(f"ResidualActionVecEnv needs a ResidualAction, got {residual!r}")
        super().__init__(venv)
        self.residual = residual

    def played(self, actions: np.ndarray) -> np.ndarray:
        scenes = self.venv.get_attr("scene")
        return np.stack(
            [
                self.residual.apply(a, {"agent": "ego", "scene": scene})
                for a, scene in zip(actions, scenes, strict=True)
            ]
        )


class NoWaitBandVecEnv(_ActionMapVecEnv):
    """Plays each policy action through a no-wait band on its wait dimension
    (:func:`agents.wait_band.apply_band`): the lowest share ``band`` of the wait action's
    range is played as "do not stop"."""

    pipelined_error = "a no-wait band needs a VecEnv that steps its actions; use 'flat'"

    def __init__(self, venv: VecEnv, band: float) -> None:
        from agents.wait_band import check_band

        super().__init__(venv)
        self.band = check_band(band)

    def played(self, actions: np.ndarray) -> np.ndarray:
        from agents.wait_band import apply_band

        return apply_band(actions, self.band)


# --------------------------------------------------------------------------- #
# Timing
# --------------------------------------------------------------------------- #


class VecEnvTimer(VecEnvWrapper):
    """Accumulates the wall time the learner waits on the vectorized environment [s].

    Measured in the learner's process around ``reset`` and ``step_async`` +
    ``step_wait``: with ``SubprocVecEnv`` it is the time blocked on the workers.
    ``first_reset_time`` is the first ``reset`` alone (it loads the compiled
    kernels, a one-time cost, also in ``env_time``).
    """

    def __init__(self, venv: VecEnv) -> None:
        super().__init__(venv)
        self.env_time = 0.0
        self.first_reset_time: float | None = None

    def reset(self) -> Any:
        t0 = time.perf_counter()
        obs = self.venv.reset()
        dt = time.perf_counter() - t0
        self.env_time += dt
        if self.first_reset_time is None:
            self.first_reset_time = dt
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        t0 = time.perf_counter()
        self.venv.step_async(actions)
        self.env_time += time.perf_counter() - t0

    def next_observations(self) -> Any:
        """:meth:`baselines.pipeline.PipelinedVecEnv.next_observations`, timed."""
        t0 = time.perf_counter()
        obs = self.venv.next_observations()
        self.env_time += time.perf_counter() - t0
        return obs

    def step_wait(self) -> Any:
        t0 = time.perf_counter()
        out = self.venv.step_wait()
        self.env_time += time.perf_counter() - t0
        return out
