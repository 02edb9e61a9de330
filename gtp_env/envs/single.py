"""Gymnasium single-agent face: the ego against a fixed opponent policy.

Registered (from :mod:`gtp_env`) as ``gtp_env/UnprotectedLeftTurn-v0``
(receding), ``gtp_env/UnprotectedLeftTurnOneShot-v0``,
``gtp_env/UnprotectedLeftTurnDiscrete-v0`` and
``gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np

from gtp_env.envs.infos import INFO_FORMATS
from gtp_env.envs.parallel import UnprotectedLeftTurnParallelEnv
from gtp_env.model.strategy import V_C, agent_bounds, strategy_to_action
from gtp_env.registry import make_agent


class ScenarioNominalPolicy:
    """The scene's nominal strategy (lane centre, cruise at the current speed, no wait).

    ``act`` maps ``info["scene"].nominal(info["agent"])`` onto the normalized
    action; the same policy as ``agents.NominalAgent``, kept here so that the
    environment can play it without importing :mod:`agents`.
    """

    def __init__(self) -> None:
        self._config: Any = None
        self._cache: dict[str, tuple] = {}

    def reset(self, seed: int | None = None) -> None:
        """Nothing to reset (deterministic)."""

    def act(self, observation: np.ndarray, info: dict[str, Any]) -> np.ndarray:
        agent, scene = info["agent"], info["scene"]
        st = scene.vehicle(agent)
        if scene.config is not self._config or len(self._cache) > 64:
            self._config, self._cache = scene.config, {}
        key = (agent, st.waypoints)
        hit = self._cache.get(key)
        if hit is None:
            # the action of the nominal strategy (committed waypoints, if any); only its
            # speed entry depends on the scene
            low, high = agent_bounds(scene.config, agent)
            base = np.clip(strategy_to_action(scene.nominal(agent), low, high), -1.0, 1.0)
            box = scene.config.box(agent)
            hit = self._cache[key] = (
                base.astype(np.float32),
                box.v_c.low,
                box.v_c.high,
                float(low[V_C]),
                float(high[V_C]),
            )
        base, v_lo, v_hi, v_c_low, v_c_high = hit
        action = base.copy()
        v = min(max(st.v, v_lo), v_hi)  # gtp_env.model.strategy.nominal_strategy
        span = v_c_high - v_c_low
        action[V_C] = min(max(2.0 * (v - v_c_low) / span - 1.0, -1.0), 1.0) if span > 0 else 0.0
        return action


def resolve_policy(policy: Any) -> Any:
    """``"nominal"``, a registered agent name (``gtp_env.registry``) or an agent object."""
    if isinstance(policy, str):
        return ScenarioNominalPolicy() if policy == "nominal" else make_agent(policy)
    if isinstance(policy, Mapping):
        raise ValueError(
            f"opponent names the opponent's policy, got the mapping {dict(policy)!r}; to "
            "override the opponent's scenario entry pass scenario={'opponent': {...}} or a "
            "dotted key, e.g. **{'opponent.speed': [5.0, 8.0]}"
        )
    if not (callable(getattr(policy, "act", None)) and callable(getattr(policy, "reset", None))):
        raise ValueError(
            "opponent must be 'nominal', a registered agent name or an object with "
            f"reset(seed=None) and act(observation, info); got {policy!r}"
        )
    return policy


class UnprotectedLeftTurnEnv(gymnasium.Env):
    """The ego's view of the unprotected left turn, against a fixed opponent policy.

    | Import             | `gymnasium.make("gtp_env/UnprotectedLeftTurn-v0")` (after `import gtp_env`) |
    |--------------------|------------------------------------------------------------------------------|
    | Other ids          | `...OneShot-v0`, `...Discrete-v0`, `...OneShotDiscrete-v0`                    |
    | Action Shape       | (6,)                                                                         |
    | Action Values      | [-1, 1]                                                                      |
    | Discrete Actions   | Discrete(36) with the default lattice                                        |
    | Observation Shape  | (16,)                                                                        |
    | Observation Values | [-1, 1]                                                                      |

    ## Description

    The ego's side of :class:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv`
    (see its card for the game, the spaces, the rewards and the episode end): the
    agent acts as `"ego"`, and the opponent's action comes from a fixed policy
    every step, `opponent.act(observation, info)` on the opponent's own
    observation and info.

    ## Action Space

    The ego's action space of the parallel environment: `Box(-1, 1, (6,), float32)`
    (normalized `x2, y2, x3, y3, v_c, tau`), or `Discrete(K)` (the ego's lattice,
    `env.unwrapped.lattice("ego")`) for the discrete ids.

    ## Observation Space

    The ego's observation of the parallel environment, `Box(low, high, (16,), float32)`:

    | Num | Observation | Min | Max |
    |-----|-------------|-----|-----|
    | 0   | own canonical x / 200 m | -1 | 1 |
    | 1   | own canonical y - R / 200 m | -1 | 1 |
    | 2   | cos of own canonical heading | -1 | 1 |
    | 3   | sin of own canonical heading | -1 | 1 |
    | 4   | own speed / V_max | 0 | 1 |
    | 5   | own arc length s / 200 m | -1 | 1 |
    | 6   | front bumper to the stop line / 200 m | -1 | 1 |
    | 7   | signed distance to the conflict zone / 200 m | -1 | 1 |
    | 8   | waypoints committed (0 or 1) | 0 | 1 |
    | 9   | opponent's centre forward of the ego / 200 m | -1 | 1 |
    | 10  | opponent's centre left of the ego / 200 m | -1 | 1 |
    | 11  | cos of the relative heading | -1 | 1 |
    | 12  | sin of the relative heading | -1 | 1 |
    | 13  | opponent's speed / V_max | 0 | 1 |
    | 14  | opponent's signed distance to the conflict zone / 200 m | -1 | 1 |
    | 15  | time / T_h | 0 | 1 |

    ## Rewards

    The ego's reward of the parallel environment, as a Python float: `-Q` of the
    executed trajectories at the end (`reward="terminal"`), or its dense split
    (`reward="dense"`); in one-shot mode `-Q` of the rolled-out pair; after
    `reward_transform="log1p"`, if given. `info` is the ego's info (`"agent"`, `"scene"`,
    `"payoff_terms"`, `"collision"`, `"outcome"`, ...; with `infos="numeric"` the numeric
    keys of the parallel environment's card) plus `"opponent_reward"`. The opponent policy
    always gets the full info (model-based opponents read its `"scene"`).

    ## Starting State

    As the parallel environment: distances and speeds drawn from the scenario.

    ## Episode End

    As the parallel environment: collision or both through (terminated), the episode
    duration `scenario.time.episode_duration` (truncated, 30 s); one step in one-shot mode.

    ## Arguments

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | `scenario` | `"default"` | name in `configs/scenarios/`, YAML path, mapping or `ScenarioConfig` |
    | `mode` | `"receding"` | `"receding"` or `"one_shot"` |
    | `render_mode` | `None` | `None`, `"rgb_array"` or `"human"` |
    | `opponent` | `"nominal"` | `"nominal"` (the scene's nominal strategy), a registered agent name or an agent object |
    | `action_type` | `"continuous"` | the ego's: `"continuous"` or `"discrete"` |
    | `opponent_action_type` | `"continuous"` | what the opponent policy returns |
    | `infos` | `"full"` | the ego's info: `"full"` or `"numeric"` (as the parallel environment) |
    | `**kwargs` | | passed on to the parallel environment (`reward`, `reward_transform`, `lattice`, `max_cycles`, `step_payoff`, `render_size`, scenario overrides; `opponent` is the policy here, so the opponent's scenario entry is overridden with a dotted key, `**{"opponent.speed": [5.0, 8.0]}`, or `scenario=`) |

    ## Version History

    * v0: initial release.
    * v0, revised 2026-12-18: `infos` (`"numeric"` for the ego's info), `reward_transform`,
      receding episodes truncated at `time.episode_duration` (30 s) instead of `T_h`;
      `state()` is the parallel env's state array, the Scene is `env.scene`.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}

    def __init__(
        self,
        scenario: Any = "default",
        mode: str = "receding",
        render_mode: str | None = None,
        *,
        opponent: Any = "nominal",
        action_type: str = "continuous",
        opponent_action_type: str = "continuous",
        infos: str = "full",
        **kwargs: Any,
    ) -> None:
        self.par = UnprotectedLeftTurnParallelEnv(
            scenario,
            mode,
            render_mode,
            action_type={"ego": action_type, "opponent": opponent_action_type},
            **kwargs,
        )
        if infos not in INFO_FORMATS:
            raise ValueError(f"infos must be one of {INFO_FORMATS}, got {infos!r}")
        self._numeric = infos == "numeric"
        self.opponent = resolve_policy(opponent)
        self.render_mode = render_mode
        self.observation_space = self.par.observation_space("ego")
        self.action_space = self.par.action_space("ego")
        self.metadata = {**type(self).metadata, "render_fps": self.par.metadata["render_fps"]}
        self._opp_obs: np.ndarray | None = None
        self._opp_info: dict[str, Any] | None = None
        self._prepared = False  # the opponent of this episode acted already (start_prepared)

    @property
    def cfg(self):
        """The scenario (:class:`gtp_env.config.ScenarioConfig`)."""
        return self.par.cfg

    def lattice(self, agent: str = "ego") -> np.ndarray:
        """The agent's lattice of discrete strategies, (K, 6)."""
        return self.par.lattice(agent)

    def state(self) -> np.ndarray:
        """The parallel environment's global state, float32 (27,) (its ``state_space``)."""
        return self.par.state()

    @property
    def scene(self):
        """The current :class:`gtp_env.model.scene.Scene`."""
        return self.par.scene

    def trajectories(self) -> dict[str, Any]:
        """The executed trajectories so far, per agent."""
        return self.par.trajectories()

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        obs, infos = self.par.reset(seed=seed, options=options)
        self._np_random = self.par.np_random
        self._np_random_seed = self.par._np_random_seed
        self.opponent.reset(seed=seed)
        self._opp_obs, self._opp_info = obs["opponent"], infos["opponent"]
        self._prepared = False
        return obs["ego"], self.par.numeric_info("ego") if self._numeric else infos["ego"]

    def prepare_episode(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> np.ndarray:
        """One-shot mode: reset, let the opponent act and roll it out (the part of the
        episode that does not depend on the ego's action), and return it packed as a
        record for :meth:`start_prepared` (:mod:`gtp_env.envs.prepared`). This env's
        episode is then over; a twin env built with the same arguments, or this one, can
        start from the record.

        Raises:
            ValueError: not one-shot mode (``reset`` arguments as :meth:`reset`).
        """
        if self.par.mode != "one_shot":
            raise ValueError(f"prepare_episode is for one-shot mode, not {self.par.mode!r}")
        obs, _ = self.reset(seed=seed, options=options)
        action = self.opponent.act(self._opp_obs, self._opp_info)
        self._opp_info = None
        return self.par.pack_prepared(action, obs)

    def start_prepared(self, record: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the episode of a :meth:`prepare_episode` record, as ``reset`` returns it:
        ``(observation, info)``; the next :meth:`step` rolls out the ego only. The
        generators (the env's and the opponent policy's) are not drawn from: the env that
        prepared the record drew them."""
        obs, info = self.par.start_prepared(record)
        self._opp_obs, self._opp_info = None, {}
        self._prepared = True
        return obs, self.par.numeric_info("ego") if self._numeric else info

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._opp_info is None:
            raise RuntimeError("call reset() before step()")
        if not self.par.agents:
            raise RuntimeError("the episode is over; call reset() to start a new one")
        actions = {"ego": action}
        if not self._prepared:
            actions["opponent"] = self.opponent.act(self._opp_obs, self._opp_info)
        obs, rewards, terms, truncs, infos = self.par.step(actions)
        self._prepared = False
        self._opp_obs, self._opp_info = obs["opponent"], infos["opponent"]
        info = self.par.numeric_info("ego") if self._numeric else infos["ego"]
        info["opponent_reward"] = float(rewards["opponent"])
        return obs["ego"], float(rewards["ego"]), bool(terms["ego"]), bool(truncs["ego"]), info

    def render(self) -> np.ndarray | None:
        return self.par.render()

    def close(self) -> None:
        self.par.close()
