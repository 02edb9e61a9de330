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

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from pettingzoo import ParallelEnv

from gtp_env.config import AGENTS, load_scenario
from gtp_env.envs.actions import ACTION_TYPES, continuous_strategy, discrete_index
from gtp_env.envs.episode import Track
from gtp_env.envs.lattice import build_lattice
from gtp_env.envs.observation import (
    OBS_DIM,
    OBS_HIGH,
    OBS_LOW,
    POSITION_SCALE,
    observation_space,
)
from gtp_env.envs.prepared import PreparedLayout
from gtp_env.geometry.frames import to_world
from gtp_env.kernels import step as kernels
from gtp_env.kernels.gap import gap_to_collision_pose
from gtp_env.model.frozen import frozen
from gtp_env.model.paths import PathBatch, build_path, build_paths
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
from gtp_env.render.viewer import PATH_AHEAD, PATH_STEP, Window, render_frame

MODES = ("one_shot", "receding")
REWARDS = ("terminal", "dense")
PATH_CACHE_SIZE = 64
"""Paths kept per environment, keyed on (agent, waypoints)."""


def _clipped_warning(agent: str, action: Any) -> str:
    return f"action of {agent!r} {np.asarray(action).tolist()} clipped to [-1, 1] (reported once per episode)"


class UnprotectedLeftTurnParallelEnv(ParallelEnv):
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
    | State              | `gtp_env.model.scene.Scene` (structured, no state space)               |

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

    Model-based agents get the structured scene: `env.state()` and
    `infos[agent]["state"]` (a `gtp_env.model.scene.Scene`).

    ## Rewards

    Minus the agent's payoff `Q` (eq. 15: `w1 I_safe + w2 I_eff + lambda max(C, 0)`).

    - `"one_shot"`: `-Q` of the rolled-out pair of strategies, in the one step.
    - `"receding"`, `reward="terminal"` (default): 0 until the last step, then `-Q`
      of the *executed* trajectories (both on the same time grid, up to the end of
      the episode; `feasible` and `max |kappa|` from the committed path).
    - `"receding"`, `reward="dense"`: `r_k = -(Q_k - Q_{k-1})`, with `Q_k` the payoff
      of the executed prefix up to decision `k` and `Q_0 = 0`; the episode's sum is
      exactly `-Q` of the executed trajectories.

    `infos[agent]` holds: `"agent"` (its name), `"state"` (the Scene), `"collision"`
    (bool, a collision so far), `"gtc"` (the gap to collision now [m]), after a step
    `"strategy"` (the 6 strategy values applied, committed waypoints included),
    `"payoff_terms"` (every term of `Payoffs.terms(agent)`: `Q`, `f`, `penalty`,
    `C`, `I_safe`, `I_eff`, `safety_zone`, `lane_boundary`, `off_road`,
    `curvature_excess`, `infeasible`, `min_gtc`, `t_min_gtc` (None when the vehicles
    never share the conflict zone), `collision`; of the executed prefix so far; a
    read-only dict, `gtp_env.model.payoff.PayoffTerms`; present at every step with
    `reward="dense"` or `step_payoff=True`, else in the last step only), at the end
    `"outcome"`
    (`"collision"`, `"cleared"` or `"timeout"`), and once per episode
    `"warnings"` (a list of messages, e.g. a clipped action).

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
    - Truncation: at the horizon `T_h` (`scenario.time.horizon`, 12 s = 24
      decisions), or after `max_cycles` decisions.

    ## Arguments

    | Argument | Default | Meaning |
    |----------|---------|---------|
    | `scenario` | `"default"` | name in `configs/scenarios/`, YAML path, mapping or `ScenarioConfig` |
    | `mode` | `"receding"` | `"receding"` or `"one_shot"` |
    | `render_mode` | `None` | `None`, `"rgb_array"` or `"human"` |
    | `reward` | `"terminal"` | `"terminal"` or `"dense"` (receding mode) |
    | `action_type` | `"continuous"` | `"continuous"`, `"discrete"`, or a dict per agent |
    | `lattice` | `None` | lattice spec of the discrete strategies (`gtp_env.envs.lattice`) |
    | `max_cycles` | `None` | truncate after this many decisions (default: the horizon) |
    | `step_payoff` | `None` | payoff terms in `infos` at every step (default: only with dense reward) |
    | `render_size` | `(600, 600)` | (width, height) of rendered frames [px] |
    | `**overrides` | | scenario values, validated as the YAML, e.g. `time={"dt": 0.1}` |

    ## Version History

    * v0: initial release (one-shot and receding modes, continuous and lattice actions).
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

        self.cfg = load_scenario(scenario, **overrides)
        self.mode = mode
        self.reward_type = reward
        self.render_mode = render_mode
        self.render_size: tuple[int, int] = size  # type: ignore[assignment]
        self.max_cycles = max_cycles
        self.step_payoff = reward == "dense" or bool(step_payoff)
        self.possible_agents = list(AGENTS)
        self.agents: list[str] = []
        self.action_types = self._action_types(action_type)
        self._bounds = {a: agent_bounds(self.cfg, a) for a in AGENTS}
        self._bound_lists = {a: (lo.tolist(), hi.tolist()) for a, (lo, hi) in self._bounds.items()}
        self._lattices = {a: build_lattice(self.cfg, a, lattice) for a in AGENTS}
        for lat in self._lattices.values():
            lat.setflags(write=False)
        self._observation_spaces = {a: observation_space() for a in AGENTS}
        self._action_spaces = {
            a: spaces.Discrete(len(self._lattices[a]))
            if self.action_types[a] == "discrete"
            else spaces.Box(-1.0, 1.0, (STRATEGY_DIM,), dtype=np.float32)
            for a in AGENTS
        }
        t = self.cfg.time
        self.decision_steps = int(round(t.decision_interval / t.dt))
        self.n_steps = t.n_steps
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
        self._payoff = ExecutedPayoff(self.cfg)
        self._nominal_waypoints = {a: nominal_strategy(self.cfg, a, 0.0)[WAYPOINTS] for a in AGENTS}
        # build_path's route and road arguments, per agent
        road = self.cfg.road
        self._path_args = {a: (self.cfg.player(a).route, road.lane_width, road.R) for a in AGENTS}
        ve, vo = self.cfg.ego.vehicle, self.cfg.opponent.vehicle
        # the boxes' half lengths and widths (ego, then opponent) of the gap to collision
        self._half_boxes = (0.5 * ve.length, 0.5 * ve.width, 0.5 * vo.length, 0.5 * vo.width)

    @staticmethod
    def _action_types(action_type: str | Mapping[str, str]) -> dict[str, str]:
        if isinstance(action_type, str):
            types = dict.fromkeys(AGENTS, action_type)
        elif isinstance(action_type, Mapping):
            unknown = set(action_type) - set(AGENTS)
            if unknown:
                raise ValueError(
                    f"action_type: unknown agents {sorted(unknown)}; expected {AGENTS}"
                )
            types = {a: action_type.get(a, "continuous") for a in AGENTS}
        else:
            raise ValueError(f"action_type must be a str or a dict per agent, got {action_type!r}")
        for a, kind in types.items():
            if kind not in ACTION_TYPES:
                raise ValueError(
                    f"action_type of {a!r} must be one of {ACTION_TYPES}, got {kind!r}"
                )
        return types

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
            self._tracks = {a: Track(self.cfg, a, self.n_steps + 1) for a in AGENTS}
        self._steps = 0
        self._decisions = 0
        self._strategies: dict[str, np.ndarray | None] = dict.fromkeys(AGENTS)
        self._warned = dict.fromkeys(AGENTS, False)
        self._q_prev = dict.fromkeys(AGENTS, 0.0)
        self._terms: dict[str, PayoffTerms] | None = None
        self._outcome: str | None = None
        # agent -> ((feasible, max_abs_kappa), strategy, warnings) of a prepared episode's
        # opponent, rolled out already (start_prepared)
        self._rolled_out: dict[str, tuple] = {}
        return self._tracks

    # ------------------------------------------------------------------ prepared one-shot episodes

    @property
    def prepared_layout(self) -> PreparedLayout:
        """The layout of this env's prepared-episode records (:mod:`gtp_env.envs.prepared`)."""
        if self._layout is None:
            self._layout = PreparedLayout(self.n_steps)
        return self._layout

    def pack_prepared(self, opponent_action: Any, ego_obs: np.ndarray) -> np.ndarray:
        """Right after :meth:`reset` in one-shot mode: roll the opponent out on its action
        (its half of the static game) and pack the episode into a record
        (:mod:`gtp_env.envs.prepared`); :meth:`start_prepared` starts from it.

        Args:
            opponent_action: the opponent's action on its reset observation.
            ego_obs: the ego's reset observation.

        Raises:
            ValueError: not one-shot mode, not right after a reset, a bad action, or a reset
                scene with committed waypoints (``options={"scene": ...}``).
        """
        if self.mode != "one_shot":
            raise ValueError(f"prepared episodes are for mode='one_shot', not {self.mode!r}")
        if self._scene is None or self._steps or not self.agents or self._rolled_out:
            raise ValueError("pack_prepared: call it right after reset()")
        scene = self._scene
        if scene.ego.waypoints is not None or scene.opponent.waypoints is not None:
            raise ValueError("pack_prepared: the reset scene has committed waypoints")
        lay = self.prepared_layout
        rec = lay.empty()
        strategy, warnings = self._strategy("opponent", opponent_action)
        rec[PreparedLayout.STRATEGY] = strategy
        rec[PreparedLayout.CLIPPED] = bool(warnings)
        rec[PreparedLayout.PATH_TERMS] = self._roll_out_one_shot("opponent", strategy)
        rec[PreparedLayout.SCENE] = (scene.ego.s, scene.ego.v, scene.opponent.s, scene.opponent.v)
        rec[PreparedLayout.GTC] = self._gtc
        if warnings:  # a clipped continuous action: kept for its warning
            rec[PreparedLayout.ACTION] = opponent_action
        rec[PreparedLayout.EGO_OBS] = ego_obs
        for a in AGENTS:
            self._tracks[a].pack(lay.track_scalars(rec, a), lay.track_buffer(rec, a))
        # the opponent's rollout is in the record: this env's episode cannot go on
        self._scene, self.agents = None, []
        return rec

    def start_prepared(self, record: np.ndarray) -> tuple[np.ndarray, dict[str, Any]]:
        """Start the episode of a :meth:`pack_prepared` record (of this env or of a twin
        built with the same arguments): the state ``reset`` left, with the opponent
        already rolled out on the recorded action. The generator is not drawn from.

        Returns:
            ``(ego observation, ego info)``; the next :meth:`step` takes the ego's action only
            (the opponent's strategy comes from the record).
        """
        if self.mode != "one_shot":
            raise ValueError(f"prepared episodes are for mode='one_shot', not {self.mode!r}")
        lay = self.prepared_layout
        rec = lay.check(record)
        se, ve, so, vo = rec[PreparedLayout.SCENE].tolist()
        scene = frozen(
            Scene,
            config=self.cfg,
            ego=frozen(VehicleState, s=se, v=ve, waypoints=None),
            opponent=frozen(VehicleState, s=so, v=vo, waypoints=None),
            time=0.0,
        )
        tracks = self._begin(scene)
        for a in AGENTS:
            tracks[a].unpack(lay.track_scalars(rec, a), lay.track_buffer(rec, a))
        self._gtc = float(rec[PreparedLayout.GTC])
        self._collision = self._gtc <= 0.0
        feasible, kappa = rec[PreparedLayout.PATH_TERMS].tolist()
        clipped = bool(rec[PreparedLayout.CLIPPED] > 0.5)
        self._warned["opponent"] = clipped
        warnings = [_clipped_warning("opponent", rec[PreparedLayout.ACTION])] if clipped else []
        self._rolled_out["opponent"] = (
            (feasible > 0.5, kappa),
            rec[PreparedLayout.STRATEGY].copy(),
            warnings,
        )
        obs = rec[PreparedLayout.EGO_OBS].astype(np.float32)
        return obs, self._info("ego", [])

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
            else:
                strategies[a], warnings[a] = self._strategy(a, actions[a])
        if self.mode == "one_shot":
            done = self._step_one_shot(strategies)
        else:
            done = self._step_receding(strategies)
        terminated = done
        truncated = not terminated and (
            self._steps >= self.n_steps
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
        warnings: list[str] = []
        if clipped and not self._warned[agent]:
            self._warned[agent] = True
            warnings.append(_clipped_warning(agent, action))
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
        k = min(self.decision_steps, self.n_steps - self._steps)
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

    def _signed_zone_distance(self, agent: str) -> float:
        """Distance to the conflict zone as observed (gtp_env.envs.observation) [m]."""
        tr = self._tracks[agent]
        return 0.0 if tr.inside else -tr.zone_distance if tr.cleared else tr.zone_distance

    def _observations(self) -> dict[str, np.ndarray]:
        e, o = self._tracks["ego"], self._tracks["opponent"]
        scene, cfg = self._scene, self.cfg
        out = np.empty((2, OBS_DIM), dtype=np.float32)
        kernels.observation_pair(
            e._buf,
            e.n - 1,
            self._signed_zone_distance("ego"),
            scene.ego.waypoints is not None,
            e.vehicle.length,
            o._buf,
            o.n - 1,
            self._signed_zone_distance("opponent"),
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
        info: dict[str, Any] = {
            "agent": agent,
            "state": self._scene,
            "collision": bool(self._collision),
            "gtc": float(self._gtc),
        }
        strategy = self._strategies[agent]
        if strategy is not None:
            info["strategy"] = strategy.tolist()
        if self._terms is not None:
            info["payoff_terms"] = self._terms[agent]  # read-only (PayoffTerms)
        if self._outcome is not None:
            info["outcome"] = self._outcome
        if warnings:
            info["warnings"] = list(warnings)
        return info

    def state(self) -> Scene:
        """The current :class:`gtp_env.model.scene.Scene` (both vehicles' s, v, waypoints; time)."""
        if self._scene is None:
            raise RuntimeError("call reset() before state()")
        return self._scene

    def trajectories(self) -> dict[str, Any]:
        """The executed trajectories so far, one-row :class:`gtp_env.model.rollout.Trajectory` per agent."""
        if self._scene is None:
            raise RuntimeError("call reset() before trajectories()")
        return {a: self._tracks[a].trajectory() for a in AGENTS}

    # ------------------------------------------------------------------ rendering

    def render(self) -> np.ndarray | None:
        """An (H, W, 3) uint8 frame in ``"rgb_array"`` mode; shows it in ``"human"`` mode."""
        if self.render_mode is None:
            gymnasium.logger.warn(
                "You are calling render method without specifying any render mode "
                "(pass render_mode='rgb_array' or 'human' to the constructor)."
            )
            return None
        if self._scene is None:
            raise RuntimeError("call reset() before render()")
        if self.render_mode == "rgb_array":
            return self._frame()
        self._show(wait=False)
        return None

    def _show(self, wait: bool) -> None:
        if self._window is None:
            self._window = Window(f"GTP-UDrive ({self.cfg.name}, {self.mode})")
        self._window.show(self._frame(), self.metadata["render_fps"] if wait else None)

    def _frame(self) -> np.ndarray:
        vehicles = {}
        for a in AGENTS:
            tr = self._tracks[a]
            trail = np.stack([tr.column("x"), tr.column("y")], axis=1)
            vehicles[a] = {
                "x": tr.last("x"),
                "y": tr.last("y"),
                "theta": tr.last("theta"),
                "v": tr.last("v"),
                "path": self._planned_path(a),
                "trail": trail,
            }
        return render_frame(
            self.cfg, vehicles, float(self._gtc), float(self._scene.time), size=self.render_size
        )

    def _planned_path(self, agent: str) -> np.ndarray | None:
        """(K, 2) world points of the path of the agent's last strategy, ahead of it [m]."""
        strategy = self._strategies[agent]
        if strategy is None:
            return None
        player, road = self.cfg.player(agent), self.cfg.road
        path = build_paths(player.route, strategy[None, :4], road.lane_width, road.R)
        s = self._tracks[agent].last("s") + np.arange(0.0, PATH_AHEAD + PATH_STEP, PATH_STEP)
        s = np.minimum(s, path.s_end[0])
        xc, yc, thc, _ = path.sample(s[None, :])
        x, y, _ = to_world(xc[0], yc[0], thc[0], player.approach, road.lane_width, road.R)
        return np.stack([x, y], axis=1)

    def close(self) -> None:
        """Close the window, if any (safe to call more than once)."""
        if self._window is not None:
            self._window.close()
            self._window = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_window"] = None
        return state
