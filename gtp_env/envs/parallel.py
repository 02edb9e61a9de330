"""The PettingZoo ``ParallelEnv`` of the GTP-UDrive unprotected left turn.

A thin adapter over the model (:mod:`gtp_env.model.scene`, :mod:`gtp_env.model.rollout`,
:mod:`gtp_env.model.payoff`): it maps actions onto strategies, rolls both vehicles
out, keeps the executed trajectories (:mod:`gtp_env.envs.episode`) and turns
payoffs into rewards. The class docstring is the environment card.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from gtp_env.config import AGENTS, load_scenario
from gtp_env.envs.actions import (
    action_types_of,
    clipped_warning,
    continuous_strategy,
    discrete_index,
)
from gtp_env.envs.episode import Track
from gtp_env.envs.infos import INFO_FORMATS, numeric_info
from gtp_env.envs.lattice import build_lattice
from gtp_env.envs.observation import (
    OBS_DIM,
    OBS_HIGH,
    OBS_LOW,
    POSITION_SCALE,
    observation_space,
)
from gtp_env.envs.prepared import PreparedEpisodes, PreparedLayout
from gtp_env.envs.rendering import Rendering
from gtp_env.envs.rewards import check_reward_transform, transform_reward
from gtp_env.envs.state import build_state, signed_zone_distance, state_space
from gtp_env.kernels import step as kernels
from gtp_env.kernels.gap import gap_to_collision_pose
from gtp_env.model.frozen import frozen
from gtp_env.model.paths import PathBatch, build_path
from gtp_env.model.payoff import ExecutedPayoff, PayoffTerms, path_terms
from gtp_env.model.scene import Scene, VehicleState, initial_scene
from gtp_env.model.strategy import (
    STRATEGY_DIM,
    TAU,
    V_C,
    WAYPOINTS,
    agent_bounds,
    nominal_strategy,
)
from gtp_env.render.viewer import Window

MODES = ("one_shot", "receding")
REWARDS = ("terminal", "dense")
PATH_CACHE_SIZE = 64
"""Paths kept per environment, keyed on (agent, waypoints)."""


class UnprotectedLeftTurnParallelEnv(PreparedEpisodes, Rendering, ParallelEnv):
    """Unprotected left turn at an unsignalized intersection: a two-player game (GTP-UDrive).

    | Import             | `gtp_env.parallel_env(mode="receding")` (or `mode="one_shot"`) |
    |--------------------|-----------------------------------------------------------------|
    | Actions            | Continuous (default) or Discrete (`action_type="discrete"`)      |
    | Parallel API       | Yes (AEC: `gtp_env.env()`)                                       |
    | Manual Control     | No                                                               |
    | Agents             | `agents= ['ego', 'opponent']`                                    |
    | Number of Agents   | 2                                                                |
    | Action Shape       | (6,)                                                             |
    | Action Values      | [-1, 1]                                                          |
    | Discrete Actions   | Discrete(36) with the default lattice                            |
    | Observation Shape  | (16,)                                                            |
    | Observation Values | [-1, 1]                                                          |
    | State Shape        | (27,) (`env.state()`; the structured scene is `env.scene`)       |
    | State Values       | [-1, 1]                                                          |

    ## Description

    The autonomous vehicle (agent `"ego"`) turns left from the south arm in front of
    an oncoming car (agent `"opponent"`, by default driving straight from the north
    arm), on two crossing two-way roads with one lane per direction (DESIGN.md
    sections 2-3). Each player picks a *strategy*: the waypoints `p2`, `p3` of its
    clothoid path through the intersection, a cruise speed `v_c` and a wait `tau`
    at the stop line. The environment builds the paths, rolls both vehicles out on
    the time grid (`dt` = 0.05 s) and pays each player minus its game-theoretic
    payoff `Q` (paper eqs. 6-16: safety indicator from the gap to collision,
    efficiency, and a penalty on safety-zone, lane, off-road and curvature
    violations). The game is general-sum: each agent gets its own reward.

    Two modes:

    - `"one_shot"` (the paper's static game): one step; both actions are whole
      strategies; the crossing is rolled out over the horizon `T_h` (12 s).
    - `"receding"` (default): a decision every `decision_interval` (0.5 s = 10
      steps). The waypoint part of an action applies until the vehicle enters its
      curve (arc length `s >= 0`, past `p1`); from then on the waypoints it drove
      in are locked (`Scene.<agent>.waypoints`) and later waypoint parts are
      ignored. The speed part (`v_c`, `tau`) always applies; `tau` counts from the
      current decision (a vehicle stopped at the line waits `tau` from now).

    ## Action Space

    Continuous (default): `Box(-1, 1, (6,), float32)`, the normalized strategy,
    mapped affinely onto the agent's strategy box (`scenario.strategy_boxes`, in
    its route's canonical frame, `y` past the stop line):

    | Num | Action | Default box, left route | Default box, straight route | Unit |
    |-----|--------|-------------------------|-----------------------------|------|
    | 0   | `x2`: mid-curve waypoint x | [-1.0, 1.75] | [1.0, 2.5] | m |
    | 1   | `y2`: mid-curve waypoint y - R | [2.5, 5.0] | [2.0, 5.0] | m |
    | 2   | `x3`: curve end x | [-7.0, -3.5] | [1.0, 2.5] | m |
    | 3   | `y3`: curve end y - R | [4.6, 5.9] | [5.5, 8.5] | m |
    | 4   | `v_c`: cruise speed | [0, 13] | [0, 13] | m/s |
    | 5   | `tau`: wait at the stop line (0 = no stop) | [0, 6] | [0, 6] | s |

    NaN, infinite or wrongly shaped actions and unknown agent keys raise
    `ValueError`; finite values outside [-1, 1] are clipped, and the first clip of
    an episode is reported in `infos[agent]["warnings"]`.

    Discrete (`action_type="discrete"`, or a dict per agent): `Discrete(K)`, an
    index into the agent's lattice of strategies, `env.lattice(agent)` of shape
    `(K, 6)` (see `gtp_env.envs.lattice`; default: nominal waypoints and two
    variants x `v_c` in {4, 7, 10, 13} m/s x `tau` in {0, 2, 4} s, K = 36).

    ## Observation Space

    `Box(low, high, (16,), float32)`, the same for both agents: each observes itself
    in its canonical frame and the other vehicle in its own body frame (x forward,
    y left). Raw quantities are divided by the scale and clipped into the bounds.

    | Num | Observation | Scale | Min | Max | Unit |
    |-----|-------------|-------|-----|-----|------|
    | 0   | own canonical x | 200 | -1 | 1 | m |
    | 1   | own canonical y - R (past the stop line) | 200 | -1 | 1 | m |
    | 2   | cos of own canonical heading | 1 | -1 | 1 | - |
    | 3   | sin of own canonical heading | 1 | -1 | 1 | - |
    | 4   | own speed | V_max = 13 | 0 | 1 | m/s |
    | 5   | own arc length s along its path (0 at p1) | 200 | -1 | 1 | m |
    | 6   | front bumper to the stop line (> 0 before it) | 200 | -1 | 1 | m |
    | 7   | distance to the conflict zone (> 0 before, 0 inside, < 0 after) | 200 | -1 | 1 | m |
    | 8   | waypoints committed (1 once in its curve) | 1 | 0 | 1 | - |
    | 9   | other's centre, forward in own body frame | 200 | -1 | 1 | m |
    | 10  | other's centre, left in own body frame | 200 | -1 | 1 | m |
    | 11  | cos of other's heading minus own heading | 1 | -1 | 1 | - |
    | 12  | sin of other's heading minus own heading | 1 | -1 | 1 | - |
    | 13  | other's speed | V_max = 13 | 0 | 1 | m/s |
    | 14  | other's distance to the conflict zone (signed as 7) | 200 | -1 | 1 | m |
    | 15  | time since the start of the episode | T_h = 12 | 0 | 1 | s |

    Entry 15 reaches 1 at `T_h` and stays there in longer receding episodes (the shipped
    receding models were trained on it); the state's clock runs to the episode duration.

    ## State

    `env.state()` (PettingZoo's global state, for centralized critics): `Box(low, high,
    (27,), float32)`, `env.state_space`. Both vehicles' full state in the *world* frame,
    positions from the intersection centre `(0, R + l)`, scaled and clipped as the
    observation (`gtp_env.envs.state`); entries 13-25 repeat 0-12 for the opponent.

    | Num | State | Scale | Min | Max | Unit |
    |-----|-------|-------|-----|-----|------|
    | 0   | ego world x - 0 | 200 | -1 | 1 | m |
    | 1   | ego world y - (R + l) | 200 | -1 | 1 | m |
    | 2   | cos of ego world heading | 1 | -1 | 1 | - |
    | 3   | sin of ego world heading | 1 | -1 | 1 | - |
    | 4   | ego speed | V_max = 13 | 0 | 1 | m/s |
    | 5   | ego arc length s (0 at p1) | 200 | -1 | 1 | m |
    | 6   | ego path curvature | 1 | -1 | 1 | 1/m |
    | 7   | ego distance to the conflict zone (signed as observation 7) | 200 | -1 | 1 | m |
    | 8   | ego waypoints committed | 1 | 0 | 1 | - |
    | 9   | ego committed x2 (0 before) | 20 | -1 | 1 | m |
    | 10  | ego committed y2, past the stop line (0 before) | 20 | -1 | 1 | m |
    | 11  | ego committed x3 (0 before) | 20 | -1 | 1 | m |
    | 12  | ego committed y3, past the stop line (0 before) | 20 | -1 | 1 | m |
    | 13  | opponent world x - 0 | 200 | -1 | 1 | m |
    | 14  | opponent world y - (R + l) | 200 | -1 | 1 | m |
    | 15  | cos of opponent world heading | 1 | -1 | 1 | - |
    | 16  | sin of opponent world heading | 1 | -1 | 1 | - |
    | 17  | opponent speed | V_max = 13 | 0 | 1 | m/s |
    | 18  | opponent arc length s (0 at p1) | 200 | -1 | 1 | m |
    | 19  | opponent path curvature | 1 | -1 | 1 | 1/m |
    | 20  | opponent distance to the conflict zone (signed) | 200 | -1 | 1 | m |
    | 21  | opponent waypoints committed | 1 | 0 | 1 | - |
    | 22  | opponent committed x2 (0 before) | 20 | -1 | 1 | m |
    | 23  | opponent committed y2, past the stop line (0 before) | 20 | -1 | 1 | m |
    | 24  | opponent committed x3 (0 before) | 20 | -1 | 1 | m |
    | 25  | opponent committed y3, past the stop line (0 before) | 20 | -1 | 1 | m |
    | 26  | time since the start of the episode | T_ep = 30 | 0 | 1 | s |

    Model-based agents read the structured scene, `env.scene` and `infos[agent]["scene"]`
    (a `gtp_env.model.scene.Scene`: both vehicles' `s`, `v`, committed waypoints, the
    time and the scenario).

    ## Rewards

    Minus the agent's payoff `Q` (eq. 15: `w1 I_safe + w2 I_eff + lambda max(C, 0)`).

    - `"one_shot"`: `-Q` of the rolled-out pair of strategies, in the one step.
    - `"receding"`, `reward="terminal"` (default): 0 until the last step, then `-Q`
      of the *executed* trajectories (both on the same time grid, up to the end of
      the episode; `feasible` and `max |kappa|` from the committed path).
    - `"receding"`, `reward="dense"`: `r_k = -(Q_k - Q_{k-1})`, with `Q_k` the payoff
      of the executed prefix up to decision `k` and `Q_0 = 0`; the episode's sum is
      exactly `-Q` of the executed trajectories.

    `reward_transform="log1p"` (for learners; `gtp_env.envs.rewards`) maps each reward
    `r` to `sign(r) log(1 + |r|)`: `-log(1 + Q)` for a terminal or one-shot reward, so
    rewards span about [-9.2, 0] instead of [-1e4, 0]; the raw reward is in
    `infos[agent]["raw_reward"]`.

    ## Infos

    `infos="full"` (default), for agents and tools: `"agent"` (its name), `"scene"` (the
    Scene), `"collision"` (bool, a collision so far), `"gtc"` (the gap to collision now
    [m]), after a step `"strategy"` (the 6 strategy values applied, committed waypoints
    included), `"payoff_terms"` (every term of `Payoffs.terms(agent)`: `Q`, `f`,
    `penalty`, `C`, `I_safe`, `I_eff`, `safety_zone`, `lane_boundary`, `off_road`,
    `curvature_excess`, `infeasible`, `min_gtc`, `t_min_gtc` (None when the vehicles
    never share the conflict zone), `collision`; of the executed prefix so far; a
    read-only dict, `gtp_env.model.payoff.PayoffTerms`; present at every step with
    `reward="dense"` or `step_payoff=True`, else in the last step only), at the end
    `"outcome"` (`"collision"`, `"cleared"` or `"timeout"`), once per episode
    `"warnings"` (a list of messages, e.g. a clipped action), and with a
    `reward_transform` `"raw_reward"`.

    `infos="numeric"`, for tensor libraries (TorchRL, BenchMARL): the same keys with
    fixed shapes and numeric dtypes from `reset` on, 0 before a value exists:

    | Key | Dtype, shape | Value |
    |-----|--------------|-------|
    | `role` | int | 0 ego, 1 opponent |
    | `collision` | bool | a collision so far |
    | `gtc` | float | the gap to collision now [m] |
    | `strategy` | float64 (6,) | the strategy applied at the last step (zeros before) |
    | `has_payoff` | bool | `payoff` holds terms (where `"payoff_terms"` would) |
    | `payoff` | float64 (14,) | the terms in the order of `gtp_env.envs.infos.PAYOFF_TERMS` (`t_min_gtc` -1 without interaction) |
    | `outcome` | int | `gtp_env.envs.infos.OUTCOMES`: 0 running, 1 collision, 2 cleared, 3 timeout |
    | `clipped` | bool | this step's action was clipped into [-1, 1] |
    | `raw_reward` | float | the reward before `reward_transform` |

    In both formats the Scene is `env.scene` and the episode's warnings are
    `env.episode_warnings` (`{agent: [message, ...]}`).

    ## Starting State

    Each vehicle starts on its approach lane centre, heading to the intersection,
    at a distance before its stop line and a speed drawn uniformly from the
    scenario's ranges (`scenario.ego.distance`, `.speed`, ...) with the episode's
    seed; `reset(options={"scene": Scene})` starts from a given scene instead (the
    episode clock restarting at 0).

    ## Episode End

    - Termination: a collision (gap to collision 0 at an executed step; the
      executed trajectories stop at that instant), or both vehicles through (each
      has entered and then cleared the conflict zone, the intersection box); in
      `"one_shot"` mode always after the single step.
    - Truncation (`"receding"`): at the episode duration (`scenario.time.episode_duration`,
      30 s = 60 decisions), or after `max_cycles` decisions. The episode is longer than
      the game's horizon `T_h` (12 s), which each decision's game looks ahead of *now*:
      a car that yields can still finish. Set `time={"episode_duration": 12.0}` for the
      episodes of the first release, which ended at `T_h`.

    ## Arguments

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | `scenario` | `"default"` | name in `configs/scenarios/`, YAML path, mapping or `ScenarioConfig` |
    | `mode` | `"receding"` | `"receding"` or `"one_shot"` |
    | `render_mode` | `None` | `None`, `"rgb_array"` or `"human"` |
    | `reward` | `"terminal"` | `"terminal"` or `"dense"` (receding mode) |
    | `action_type` | `"continuous"` | `"continuous"`, `"discrete"`, or a dict per agent |
    | `lattice` | `None` | lattice spec of the discrete strategies (`gtp_env.envs.lattice`) |
    | `max_cycles` | `None` | truncate after this many decisions (default: the episode duration) |
    | `step_payoff` | `None` | payoff terms in `infos` at every step (default: only with dense reward) |
    | `infos` | `"full"` | `"full"` (objects and text, for agents) or `"numeric"` (fixed numeric keys, for tensor libraries) |
    | `reward_transform` | `None` | `None` (`-Q`), `"log1p"` (`sign(r) log(1 + abs(r))`) or `"log_capped"` (`-log(1 + min(Q, 5) / 0.01)`, payoff rewards only: not with `reward="dense"`) |
    | `render_size` | `(600, 600)` | (width, height) of rendered frames [px] |
    | `**overrides` | | scenario values, validated as the YAML, e.g. `time={"dt": 0.1}` |

    ## Version History

    * v0: initial release (one-shot and receding modes, continuous and lattice actions).
    * v0, revised 2026-12-18: `state()` is a float32 array in `state_space` (the Scene
      moved to `env.scene` and `infos[agent]["scene"]`); receding episodes are truncated
      at `time.episode_duration` (30 s) instead of the horizon `T_h`; `infos="numeric"`;
      `reward_transform`. One-shot transitions are unchanged.
    """

    metadata = {
        "render_modes": ["human", "rgb_array"],
        "name": "gtp_udrive_v0",
        "is_parallelizable": True,
        "render_fps": 2,
    }

    def __init__(
        self,
        scenario: Any = "default",
        mode: str = "receding",
        render_mode: str | None = None,
        *,
        reward: str = "terminal",
        action_type: str | Mapping[str, str] = "continuous",
        lattice: Any = None,
        max_cycles: int | None = None,
        step_payoff: bool | None = None,
        render_size: tuple[int, int] = (600, 600),
        infos: str = "full",
        reward_transform: str | None = None,
        **overrides: Any,
    ) -> None:
        if mode not in MODES:
            raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
        if reward not in REWARDS:
            raise ValueError(f"reward must be one of {REWARDS}, got {reward!r}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        if max_cycles is not None and (
            isinstance(max_cycles, bool) or not isinstance(max_cycles, int) or max_cycles < 1
        ):
            raise ValueError(f"max_cycles must be a positive int or None, got {max_cycles!r}")
        size = tuple(render_size)
        if len(size) != 2 or not all(isinstance(v, int) and v > 0 for v in size):
            raise ValueError(f"render_size must be (width, height) in pixels, got {render_size!r}")
        if infos not in INFO_FORMATS:
            raise ValueError(f"infos must be one of {INFO_FORMATS}, got {infos!r}")
        # a one-shot reward is -Q whatever ``reward`` says
        self.reward_transform = check_reward_transform(
            reward_transform, None if mode == "one_shot" else reward
        )
        self.infos_format = infos

        self.cfg = load_scenario(scenario, **overrides)
        self.mode = mode
        self.reward_type = reward
        self.render_mode = render_mode
        self.render_size: tuple[int, int] = size  # type: ignore[assignment]
        self.max_cycles = max_cycles
        self.step_payoff = reward == "dense" or bool(step_payoff)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.action_types = action_types_of(action_type)
        self._bounds = {a: agent_bounds(self.cfg, a) for a in AGENTS}
        self._bound_lists = {a: (lo.tolist(), hi.tolist()) for a, (lo, hi) in self._bounds.items()}
        self._lattices = {a: build_lattice(self.cfg, a, lattice) for a in AGENTS}
        for lat in self._lattices.values():
            lat.setflags(write=False)
        self._observation_spaces = {a: observation_space() for a in AGENTS}
        self.state_space = state_space()
        self._action_spaces = {
            a: spaces.Discrete(len(self._lattices[a]))
            if self.action_types[a] == "discrete"
            else spaces.Box(-1.0, 1.0, (STRATEGY_DIM,), dtype=np.float32)
            for a in AGENTS
        }
        t = self.cfg.time
        self.decision_steps = int(round(t.decision_interval / t.dt))
        self.n_steps = t.n_steps
        # time steps of the longest episode: T_h one-shot, the episode duration receding
        self.episode_steps = t.n_steps if mode == "one_shot" else t.episode_steps
        # an instance copy: the class-level metadata is never written
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / t.decision_interval}
        self._np_random: np.random.Generator | None = None
        self._np_random_seed: int | None = None
        self._scene: Scene | None = None
        self._window: Window | None = None
        self._paths: dict[tuple, Any] = {}
        self._gtc_buf = np.empty(self.decision_steps)
        self._tracks: dict[str, Track] | None = None
        self._layout: PreparedLayout | None = None
        self._rolled_out: dict[str, tuple] = {}
        self._episode_warnings: dict[str, list[str]] = {a: [] for a in AGENTS}
        self._payoff = ExecutedPayoff(self.cfg)
        self._nominal_waypoints = {a: nominal_strategy(self.cfg, a, 0.0)[WAYPOINTS] for a in AGENTS}
        # build_path's route and road arguments, per agent
        road = self.cfg.road
        self._path_args = {a: (self.cfg.player(a).route, road.lane_width, road.R) for a in AGENTS}
        ve, vo = self.cfg.ego.vehicle, self.cfg.opponent.vehicle
        # the boxes' half lengths and widths (ego, then opponent) of the gap to collision
        self._half_boxes = (0.5 * ve.length, 0.5 * ve.width, 0.5 * vo.length, 0.5 * vo.width)

    # ------------------------------------------------------------------ spaces, seeding

    def observation_space(self, agent: str) -> spaces.Box:
        """The (cached) observation space of ``agent``."""
        return self._observation_spaces[self._check_agent(agent)]

    def action_space(self, agent: str) -> spaces.Space:
        """The (cached) action space of ``agent``: Box(-1, 1, (6,)) or Discrete(K)."""
        return self._action_spaces[self._check_agent(agent)]

    def lattice(self, agent: str) -> np.ndarray:
        """The agent's lattice of discrete strategies, (K, 6) strategy units (read-only)."""
        return self._lattices[self._check_agent(agent)]

    def strategy_bounds(self, agent: str) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper corner of the agent's strategy box (strategy units), (6,) each."""
        low, high = self._bounds[self._check_agent(agent)]
        return low.copy(), high.copy()

    @property
    def np_random(self) -> np.random.Generator:
        """The environment's random generator (seeded by ``reset(seed=...)``)."""
        if self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random()
        return self._np_random

    @staticmethod
    def _check_agent(agent: str) -> str:
        if agent not in AGENTS:
            raise ValueError(f"unknown agent {agent!r}; expected one of {list(AGENTS)}")
        return agent

    # ------------------------------------------------------------------ reset

    def reset(
        self, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]]]:
        """Start an episode.

        Args:
            seed: seeds the environment's generator (initial distances and speeds).
            options: ``{"scene": Scene}`` starts from that scene (its config must be
                this environment's; the episode clock restarts at 0, so the scene's
                ``time`` is replaced by 0); other keys are ignored.

        Returns:
            ``(observations, infos)`` per agent.
        """
        if options is not None and not isinstance(options, Mapping):
            raise ValueError(
                f"options must be a dict (e.g. {{'scene': Scene}}) or None, got {options!r}"
            )
        if seed is not None or self._np_random is None:
            self._np_random, self._np_random_seed = seeding.np_random(seed)
        scene = (options or {}).get("scene")
        if scene is None:
            scene = initial_scene(self.cfg, self._np_random)
        else:
            self._check_scene(scene)
            scene = dataclasses.replace(scene, time=0.0)  # the episode clock starts at 0
        tracks = self._begin(scene)
        for a in AGENTS:
            tracks[a].start(scene)
        self._gtc = self._gtc_now()
        self._collision = self._gtc <= 0.0
        if self.step_payoff and self.mode == "receding":
            self._terms = self._executed_terms()
        obs = self._observations()
        infos = {a: self._info(a, []) for a in AGENTS}
        if self.render_mode == "human":
            self._show(wait=False)
        return obs, infos

    def _begin(self, scene: Scene) -> dict[str, Track]:
        """The episode bookkeeping a reset starts from ``scene`` (the tracks, not yet started)."""
        self.agents = self.possible_agents[:]
        self._scene = scene
        if self._tracks is None:
            self._tracks = {a: Track(self.cfg, a, self.episode_steps + 1) for a in AGENTS}
        self._steps = 0
        self._decisions = 0
        self._strategies: dict[str, np.ndarray | None] = dict.fromkeys(AGENTS)
        self._warned = dict.fromkeys(AGENTS, False)
        self._clipped = dict.fromkeys(AGENTS, False)  # this step's action was clipped
        self._raw_rewards = dict.fromkeys(AGENTS, 0.0)  # before reward_transform
        self._episode_warnings: dict[str, list[str]] = {a: [] for a in AGENTS}
        self._q_prev = dict.fromkeys(AGENTS, 0.0)
        self._terms: dict[str, PayoffTerms] | None = None
        self._outcome: str | None = None
        # agent -> ((feasible, max_abs_kappa), strategy, warnings) of a prepared episode's
        # opponent, rolled out already (start_prepared)
        self._rolled_out: dict[str, tuple] = {}
        return self._tracks

    def _check_scene(self, scene: Any) -> None:
        if not isinstance(scene, Scene):
            raise ValueError(f"options['scene'] must be a gtp_env.model.scene.Scene, got {scene!r}")
        if scene.config != self.cfg:
            raise ValueError(
                "options['scene'] was built for another scenario than this environment's"
            )
        for a in AGENTS:
            st = scene.vehicle(a)
            if not (math.isfinite(st.s) and math.isfinite(st.v)):
                raise ValueError(f"options['scene'].{a} must have finite s and v, got {st}")
            if st.s >= 0.0 and st.waypoints is None:
                raise ValueError(
                    f"options['scene'].{a} is past p1 (s = {st.s} >= 0) and must carry the "
                    "waypoints it is committed to"
                )

    # ------------------------------------------------------------------ step

    def step(self, actions: dict[str, Any]) -> tuple[dict, dict, dict, dict, dict]:
        """Apply both agents' actions (a dict keyed by agent).

        Returns:
            ``(observations, rewards, terminations, truncations, infos)`` per agent.

        After :meth:`start_prepared` the opponent has acted already: only the ego's action
        is given.

        Raises:
            ValueError: a bad action, an unknown agent key, a missing action, or an action
                for a prepared episode's opponent.
            RuntimeError: the episode is over (call :meth:`reset`).
        """
        if self._scene is None:
            raise RuntimeError("call reset() before step()")
        if not self.agents:
            raise RuntimeError("the episode is over; call reset() to start a new one")
        if not isinstance(actions, Mapping):
            raise ValueError(f"actions must be a dict keyed by agent, got {type(actions).__name__}")
        unknown = [a for a in actions if a not in AGENTS]
        if unknown:
            raise ValueError(f"unknown agent key(s) {unknown}; expected {list(AGENTS)}")
        rolled = self._rolled_out
        missing = [a for a in self.agents if a not in actions and a not in rolled]
        if missing:
            raise ValueError(f"missing action(s) for {missing}; every live agent must act")
        acted = [a for a in actions if a in rolled]
        if acted:
            raise ValueError(
                f"action(s) for {acted}: in a prepared episode the opponent acted already "
                "(start_prepared); give the ego's action only"
            )
        strategies, warnings = {}, {}
        for a in AGENTS:
            if a in rolled:  # a prepared episode's opponent: its strategy came with the record
                strategies[a], warnings[a] = rolled[a][1].copy(), list(rolled[a][2])
                self._clipped[a] = bool(warnings[a])  # its first action: warned iff clipped
            else:
                strategies[a], warnings[a] = self._strategy(a, actions[a])
        if self.mode == "one_shot":
            done = self._step_one_shot(strategies)
        else:
            done = self._step_receding(strategies)
        terminated = done
        truncated = not terminated and (
            self._steps >= self.episode_steps
            or (self.max_cycles is not None and self._decisions >= self.max_cycles)
        )
        over = terminated or truncated
        if over:
            cleared = all(self._tracks[a].cleared for a in AGENTS)
            self._outcome = "collision" if self._collision else "cleared" if cleared else "timeout"
        rewards = self._rewards(over)
        obs = self._observations()
        infos = {a: self._info(a, warnings[a]) for a in AGENTS}
        terminations = dict.fromkeys(AGENTS, bool(terminated))
        truncations = dict.fromkeys(AGENTS, bool(truncated))
        if over:
            self.agents = []
        if self.render_mode == "human":
            self._show(wait=True)
        return obs, rewards, terminations, truncations, infos

    def check_action(self, agent: str, action: Any) -> None:
        """Raise the ValueError :meth:`step` would raise for ``agent``'s ``action`` (no effect
        otherwise; the AEC face checks each action on its agent's turn with it)."""
        self._mapped_action(self._check_agent(agent), action)

    def _mapped_action(self, agent: str, action: Any) -> tuple[np.ndarray, bool]:
        """``(strategy (6,), clipped)`` of a valid action (a new array), or a ValueError."""
        if self.action_types[agent] == "discrete":
            k = discrete_index(action, agent, len(self._lattices[agent]))
            return self._lattices[agent][k].copy(), False
        low, high = self._bound_lists[agent]
        return continuous_strategy(action, agent, low, high)

    def _strategy(self, agent: str, action: Any) -> tuple[np.ndarray, list[str]]:
        """The strategy (6,) of an action, committed waypoints applied, and its warnings.

        Actions map into the agent's box by construction, so the strategy needs no
        further check (:func:`gtp_env.model.scene.committed` without the validation).
        """
        strategy, clipped = self._mapped_action(agent, action)
        self._clipped[agent] = clipped
        warnings: list[str] = []
        if clipped and not self._warned[agent]:
            self._warned[agent] = True
            warnings.append(clipped_warning(agent, action))
        wp = getattr(self._scene, agent).waypoints
        if wp is not None:
            strategy[WAYPOINTS] = wp
        return strategy, warnings

    def _step_one_shot(self, strategies: dict[str, np.ndarray]) -> bool:
        """The static game: both strategies rolled out over the whole horizon and their
        payoffs, exactly :func:`gtp_env.model.scene.evaluate` of the two strategies."""
        k = self.n_steps
        rolled = self._rolled_out
        path_terms = tuple(
            rolled[a][0] if a in rolled else self._roll_out_one_shot(a, strategies[a])
            for a in AGENTS
        )
        self._terms = self._executed_terms(path_terms)
        self._strategies = dict(strategies)
        self._steps = k
        self._decisions = 1
        self._collision = self._terms["ego"]["collision"]
        self._scene = self._advance(strategies, k)
        self._gtc = self._gtc_now()
        return True

    def _roll_out_one_shot(self, agent: str, strategy: np.ndarray) -> tuple[bool, float]:
        """Roll ``agent``'s track over the whole horizon on ``strategy``; returns its path's
        ``(feasible, max_abs_kappa)`` (:func:`gtp_env.model.payoff.path_terms`)."""
        k = self.n_steps
        tr, path = self._tracks[agent], self._path(agent, strategy)
        skipped = tr.extend(path, strategy[V_C], strategy[TAU], k)
        tr.keep(k, skipped, path if tr._buf[0, k] >= 0.0 else None)
        return path_terms(path)

    def _step_receding(self, strategies: dict[str, np.ndarray]) -> bool:
        scene = self._scene
        k = min(self.decision_steps, self.episode_steps - self._steps)
        tracks = self._tracks
        paths, skipped = {}, {}
        for a in AGENTS:
            tr, v_c = tracks[a], strategies[a][V_C]
            if scene.vehicle(a).waypoints is None and tr.last("s") + tr.lookahead(v_c, k) < 0.0:
                # far from the line: the chunk lies on the approach L1, the same for every
                # path of the route (gtp_env.kernels.speed.lookahead), so skip fitting the curve
                paths[a] = self._path(a, self._nominal_waypoints[a])
            else:
                paths[a] = self._path(a, strategies[a])
            skipped[a] = tr.extend(paths[a], v_c, strategies[a][TAU], k)
        # collision check on the k new steps only (eqs. 7-8)
        lo = tracks["ego"].n
        hit = kernels.first_contact(
            tracks["ego"]._buf,
            tracks["opponent"]._buf,
            lo,
            lo + k,
            *self._half_boxes,
            self._gtc_buf,
        )
        n_new = k if hit < 0 else hit + 1
        self._gtc = float(self._gtc_buf[n_new - 1])
        self._collision = self._collision or hit >= 0
        for a in AGENTS:
            tr = tracks[a]
            locked = scene.vehicle(a).waypoints is not None or tr._buf[0, tr.n + n_new - 1] >= 0.0
            tr.keep(n_new, skipped[a], paths[a] if locked else None)
        self._strategies = dict(strategies)
        self._steps += n_new
        self._decisions += 1
        self._scene = self._advance(strategies, n_new)
        if self.step_payoff:
            self._terms = self._executed_terms()
        return self._collision or all(tracks[a].cleared for a in AGENTS)

    def _path(self, agent: str, strategy: np.ndarray) -> PathBatch:
        """The one-row path of the strategy's waypoints, cached per agent and waypoints
        (committed waypoints, lattices and nominal play repeat them)."""
        key = (agent, *strategy[WAYPOINTS].tolist())
        paths = self._paths.get(key)
        if paths is None:
            route, lane_width, R = self._path_args[agent]
            paths = build_path(route, key[1:], lane_width, R)
            if len(self._paths) >= PATH_CACHE_SIZE:
                self._paths.pop(next(iter(self._paths)))
            self._paths[key] = paths
        return paths

    def _advance(self, strategies: dict[str, np.ndarray], n_new: int) -> Scene:
        """The scene after ``n_new`` more steps (tracks already appended)."""
        scene = self._scene
        states = []
        for a in AGENTS:
            s, v = self._tracks[a].point()[:2]
            wp = getattr(scene, a).waypoints
            if wp is None and s >= 0.0:
                wp = tuple(strategies[a][WAYPOINTS].tolist())
            states.append(frozen(VehicleState, s=s, v=v, waypoints=wp))
        ego, opponent = states
        return frozen(
            Scene, config=self.cfg, ego=ego, opponent=opponent, time=self._steps * self.cfg.time.dt
        )

    def _rewards(self, over: bool) -> dict[str, float]:
        """Each agent's reward, after ``reward_transform`` (the raw ones are kept)."""
        raw = self._raw_rewards = self._raw_rewards_of(over)
        if self.reward_transform is None:
            return raw
        return {a: transform_reward(self.reward_transform, r) for a, r in raw.items()}

    def _raw_rewards_of(self, over: bool) -> dict[str, float]:
        if self.mode == "one_shot":
            return {a: -self._terms[a]["Q"] for a in AGENTS}
        if self.reward_type == "dense":
            out = {}
            for a in AGENTS:
                q = self._terms[a]["Q"]
                out[a] = -(q - self._q_prev[a])
                self._q_prev[a] = q
            return out
        if not over:
            return dict.fromkeys(AGENTS, 0.0)
        if not self.step_payoff:
            self._terms = self._executed_terms()
        return {a: -self._terms[a]["Q"] for a in AGENTS}

    # ------------------------------------------------------------------ observations, infos

    def _executed_terms(
        self, path_terms: tuple[tuple[bool, float], tuple[bool, float]] | None = None
    ) -> dict[str, PayoffTerms]:
        """Both agents' payoff terms of the tracks executed so far, from the model
        (:class:`gtp_env.model.payoff.ExecutedPayoff`). ``path_terms``: the
        ``(feasible, max_abs_kappa)`` of whole-horizon rollouts (one-shot mode); by default
        those of the paths each track drove."""
        ego, opp = self._tracks["ego"], self._tracks["opponent"]
        if path_terms is None:
            path_terms = (ego.path_terms(), opp.path_terms())
        return self._payoff.terms(ego.buffer, opp.buffer, min(ego.n, opp.n), path_terms)

    def _gtc_now(self) -> float:
        """Gap to collision at the current instant [m] (eqs. 7-8)."""
        xe, ye, te = self._tracks["ego"].point()[2:5]
        xo, yo, to = self._tracks["opponent"].point()[2:5]
        hle, hwe, hlo, hwo = self._half_boxes
        return float(
            gap_to_collision_pose(
                xe,
                ye,
                math.cos(te),
                math.sin(te),
                hle,
                hwe,
                xo,
                yo,
                math.cos(to),
                math.sin(to),
                hlo,
                hwo,
            )
        )

    def _observations(self) -> dict[str, np.ndarray]:
        e, o = self._tracks["ego"], self._tracks["opponent"]
        scene, cfg = self._scene, self.cfg
        out = np.empty((2, OBS_DIM), dtype=np.float32)
        kernels.observation_pair(
            e._buf,
            e.n - 1,
            signed_zone_distance(e),
            scene.ego.waypoints is not None,
            e.vehicle.length,
            o._buf,
            o.n - 1,
            signed_zone_distance(o),
            scene.opponent.waypoints is not None,
            o.vehicle.length,
            cfg.road.R,
            POSITION_SCALE,
            cfg.safety.v_max,
            scene.time / cfg.time.horizon,
            OBS_LOW,
            OBS_HIGH,
            out,
        )
        return {"ego": out[0], "opponent": out[1]}

    def _info(self, agent: str, warnings: list[str]) -> dict[str, Any]:
        """``agent``'s info in the format of ``infos`` (:mod:`gtp_env.envs.infos`);
        ``warnings``: this step's new messages."""
        if warnings:
            self._episode_warnings[agent].extend(warnings)
        if self.infos_format == "numeric":
            return self.numeric_info(agent)
        strategy = self._strategies[agent]
        info: dict[str, Any] = {
            "agent": agent,
            "scene": self._scene,
            "collision": bool(self._collision),
            "gtc": float(self._gtc),
        }
        if strategy is not None:
            info["strategy"] = strategy.tolist()
            if self.reward_transform is not None:
                info["raw_reward"] = self._raw_rewards[agent]
        if self._terms is not None:
            info["payoff_terms"] = self._terms[agent]  # read-only (PayoffTerms)
        if self._outcome is not None:
            info["outcome"] = self._outcome
        if warnings:
            info["warnings"] = list(warnings)
        return info

    def payoff_terms(self, agent: str) -> Any:
        """``agent``'s payoff terms of the last step (read-only ``PayoffTerms``: ``Q``,
        ``safety_zone``, ...), or None before its first payoff."""
        if agent not in self.possible_agents:
            raise ValueError(f"unknown agent {agent!r}; expected one of {self.possible_agents}")
        terms = getattr(self, "_terms", None)  # set from the first reset on
        return None if terms is None else terms[agent]

    def numeric_info(self, agent: str) -> dict[str, Any]:
        """``agent``'s info in the ``infos="numeric"`` format (:mod:`gtp_env.envs.infos`) at
        the current instant, whatever this env's ``infos``."""
        if self._tracks is None:
            raise RuntimeError("call reset() before numeric_info()")
        return numeric_info(
            AGENTS.index(self._check_agent(agent)),
            self._collision,
            self._gtc,
            self._strategies[agent],
            None if self._terms is None else self._terms[agent],
            self._outcome,
            self._clipped[agent],
            self._raw_rewards[agent],
        )

    def state(self) -> np.ndarray:
        """PettingZoo's global state: both vehicles' full state and the clock, a new float32
        array (27,) in :attr:`state_space` (layout: :mod:`gtp_env.envs.state`)."""
        if self._scene is None:
            raise RuntimeError("call reset() before state()")
        return build_state(self._tracks, self._scene, self.cfg)

    @property
    def scene(self) -> Scene:
        """The current :class:`gtp_env.model.scene.Scene` (both vehicles' s, v, committed
        waypoints; the time; the scenario): what model-based agents read."""
        if self._scene is None:
            raise RuntimeError("call reset() before reading env.scene")
        return self._scene

    @property
    def episode_warnings(self) -> dict[str, list[str]]:
        """The warnings of the episode so far (or of the last one), per agent (copies)."""
        return {a: list(w) for a, w in self._episode_warnings.items()}

    def trajectories(self) -> dict[str, Any]:
        """The executed trajectories so far, one-row :class:`gtp_env.model.rollout.Trajectory` per agent."""
        if self._scene is None:
            raise RuntimeError("call reset() before trajectories()")
        return {a: self._tracks[a].trajectory() for a in AGENTS}

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_window"] = None
        return state
