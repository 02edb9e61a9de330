"""The GTP-UDrive adapter: an agent of the shared interface at the wheel of highway-env's ego.

:class:`HighwayAdapter` plays one of our games per leading threat
(:mod:`agents.highway.threats`), checks every candidate plan against every
threat in highway-env's geometry (the shield, :mod:`agents.highway.shield`),
and drives the chosen plan through the :class:`~agents.highway.actuator.Actuator`.
Each decision is kept as a :class:`Decision`.
"""

from __future__ import annotations

import copy
import time
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Any

import gymnasium as gym
import numpy as np
from highway_env.envs.common.action import DiscreteMetaAction

from agents.gtp.agent import GTPAgent
from agents.highway.actuator import (
    Actuator,
    distance_travelled,
    launch_profile,
    leader_state,
    window_grid,
)
from agents.highway.footprint import footprints
from agents.highway.plans import action_sequences
from agents.highway.predict import idm_arc_lengths
from agents.highway.road import EgoRoute, vehicle_route
from agents.highway.scenario import DESTINATION, highway_scenario
from agents.highway.shield import (
    MAX_STRETCH,
    MERGE_STRETCH,
    Candidate,
    Strip,
    check_separation,
    occupancy_window,
    safe_meta_actions,
    window_union,
    yield_plans,
)
from agents.highway.simulate import SIM_HORIZON, road_rollout, rollout_arc_lengths
from agents.highway.threats import Threat, find_threats, scene_observation, threat_scene
from gtp_env.config import ScenarioConfig
from gtp_env.model.rollout import rollout_strategies
from gtp_env.model.scene import Scene, evaluate, rollout_agent
from gtp_env.model.strategy import V_C, action_to_strategy, agent_bounds

LEAD_FIRM_BRAKE = 1.0
"""IDM deceleration behind a car ahead from which the meta actions must not cover more
distance than the capped plan [m/s^2] (issue 21: a mild -0.7 m/s^2 forced SLOWER)."""
ARRIVE_DISTANCE = 25.0
"""How far into its exit lane highway-env counts the ego as arrived
(``IntersectionEnv.has_arrived``'s ``exit_distance``) [m]."""
TRACK_HORIZON = 3.0
"""How far a smooth plan is compared with the sequences of meta actions that could drive
it (:meth:`HighwayAdapter._track`) [s]."""
WAIT_SLACK = 1.0
"""A decision *waits* when its planned speed ends this far below "go"'s [m/s]."""
AGENT_PREFERENCE = 0.05
"""Efficiency-index margin by which the agent's own plan is preferred to the shield's
fallbacks [-] (0.05 = 5 % of V_max in mean speed)."""


def default_gtp_agent() -> GTPAgent:
    """A fresh :class:`agents.GTPAgent` (fast mode)."""
    return GTPAgent()


@dataclass
class Decision:
    """What the adapter saw and decided at one highway-env decision."""

    time: float
    """highway-env episode time [s]."""
    s_ego: float
    """The ego's arc length from its highway-env stop line [m]."""
    v_ego: float
    """The ego's speed [m/s]."""
    threats: list[Threat]
    """The cars played against (most threatening first; empty: nobody)."""
    scenes: list[Scene]
    """Our scene of each game."""
    strategies: list[np.ndarray]
    """The agent's strategy (6,) in each game."""
    candidates: list[Candidate]
    """Every plan considered (the agent's, then the fallbacks), checked against every game."""
    chosen: int
    """Index of the plan driven in ``candidates``."""
    t: np.ndarray
    """Time grid of the planned speed [s]."""
    v_plan: np.ndarray
    """The planned speed the action tracks (IDM-capped) [m/s]."""
    leader_accel: float | None
    """IDM acceleration behind a car ahead, when one caps the plan [m/s^2]."""
    action: Any
    """The highway-env action sent."""
    wall_time: float
    """Wall time of the whole decision [s]."""
    agent_time: float
    """Wall time spent in the agents' ``act`` [s]."""
    checked: list[Threat | None] = dataclass_field(default_factory=list)
    """The threat of each entry of a candidate's ``separation`` (None: the stand-in)."""
    margin: float = 0.5
    """The shield's margin at this decision [s]."""

    @property
    def shielded(self) -> bool:
        """Whether the check in highway-env's geometry overruled the agent's plans."""
        return self.candidates[self.chosen].source not in ("agent",)

    @property
    def go_speed(self) -> float:
        """Speed at the end of the window of the plan "go at full speed" [m/s] (nan: none)."""
        go = [c for c in self.candidates if c.source == "go"]
        return float(np.interp(self.t[-1], go[0].t, go[0].v)) if go else float("nan")

    @property
    def waiting(self) -> bool:
        """The ego holds back: its planned speed at the window's end is more than
        :data:`WAIT_SLACK` below the "go" plan's."""
        return bool(float(self.v_plan[-1]) < self.go_speed - WAIT_SLACK)

    @property
    def held_by(self) -> Threat | None:
        """The car that keeps "go" from passing the shield: the smallest separation of the
        go plan when it is below the margin (None: go was safe, or no go plan)."""
        go = [c for c in self.candidates if c.source == "go"]
        if not go or not go[0].separation:
            return None
        j = int(np.argmin(go[0].separation))
        if go[0].separation[j] >= self.margin or j >= len(self.checked):
            return None
        return self.checked[j]


WAIT_FIELDS = (
    "wait_s",
    "wait_for",
    "wait_priority",
    "wait_ttc",
    "wait_by",
    "stop_s",
    "v_after_wait",
)
"""The per-episode diagnosis of the ego's waits (:func:`wait_diagnosis`)."""


def _car_name(threat: Threat) -> str:
    """A car's name in the diagnosis: its approach and route, and highway-env's id."""
    return f"{threat.approach}-{threat.path.route}#{id(threat.vehicle) % 1000}"


def wait_diagnosis(decisions: list[Decision], period: float = 1.0) -> dict[str, Any]:
    """What the ego waited for in one episode, from its decisions (:data:`WAIT_FIELDS`).

    - ``wait_s``: time spent in waiting decisions (:attr:`Decision.waiting`) [s];
    - ``wait_for``: the car that held it for the most of them (:attr:`Decision.held_by`,
      ``"approach-route#id"``; ``""`` when it never waited, ``"none"`` when no car kept
      "go" from passing the shield);
    - ``wait_priority``: whether highway-env gives that car the right of way (1/0);
    - ``wait_ttc``: that car's median time to the conflict over those decisions [s];
    - ``wait_by``: ``"game"`` when the agent's own plan waited in most of them, else
      ``"shield"`` (a fallback of the shield was driven);
    - ``stop_s``: the ego's highway-env arc length when it first came to rest
      (below 0.5 m/s; 0 = its stop line, negative before) [m];
    - ``v_after_wait``: its mean speed over the decisions after its last wait [m/s].

    Args:
        decisions: the episode's :class:`Decision` list (``HighwayAdapter.decisions``).
        period: time between decisions [s].
    """
    waits = [d for d in decisions if d.waiting]
    out: dict[str, Any] = dict.fromkeys(WAIT_FIELDS, float("nan"))
    out.update(wait_s=period * len(waits), wait_for="", wait_by="")
    stops = [d.s_ego for d in decisions if d.v_ego < 0.5]
    out["stop_s"] = float(stops[0]) if stops else float("nan")
    if not waits:
        return out
    last = max(i for i, d in enumerate(decisions) if d.waiting)
    after = [d.v_ego for d in decisions[last + 1 :]]
    out["v_after_wait"] = float(np.mean(after)) if after else float("nan")
    held: dict[int, list[Threat]] = {}
    for d in waits:
        th = d.held_by
        if th is not None:
            held.setdefault(id(th.vehicle), []).append(th)
    if held:
        car = max(held.values(), key=len)
        out["wait_for"] = _car_name(car[0])
        out["wait_priority"] = int(car[0].has_priority)
        out["wait_ttc"] = float(np.median([th.time_to_conflict for th in car]))
    else:
        out["wait_for"] = "none"
    by_game = sum(not d.shielded for d in waits)
    out["wait_by"] = "game" if by_game > len(waits) / 2 else "shield"
    return out


class HighwayAdapter:
    """Lets an agent of the shared interface drive highway-env's intersection ego.

    At each decision: one game per leading threat
    (:func:`~agents.highway.threats.find_threats`,
    :func:`~agents.highway.threats.threat_scene`) and the agent's strategy in each; then every
    candidate plan (the agent's plans, "go" at ``v_max``, and "yield" plans:
    brake to rest before a strip or at once, wait, pull away) is checked
    against every threat in highway-env's own geometry **[choice: highway-shield]** (a safety
    shield; our compact intersection is not highway-env's, so a gap in our
    geometry does not guarantee one there): the plan's occupancy of each
    threat's lane strip (:class:`~agents.highway.road.Conflict`) must be ``margin`` seconds apart
    from the threat's occupancy of the ego's strip, the threat predicted by
    ``threat_model``: by default highway-env's road rolled forward without the
    ego (:mod:`agents.highway.simulate`); else as in its game (a car with the
    right of way at the speed its IDM tracks, a negotiating car as in the
    agent's ``last_equilibrium``) together with highway-env's IDM
    (:mod:`agents.highway.predict`). Of the plans that pass, the one with the best efficiency index of
    eq. 6 over the horizon is driven, the agent's own plan winning ties within
    :data:`AGENT_PREFERENCE` (the shield stands in for the safety terms of the
    payoff); when none passes, the one with the largest separation. Meta
    actions are then restricted to those whose held response still leaves a
    safe way on (:func:`~agents.highway.shield.safe_meta_actions`).

    Args:
        agent: the agent (``reset(seed)``, ``act(observation, info)``), e.g.
            :class:`agents.GTPAgent`; it receives ``info = {"agent": "ego",
            "scene": Scene}`` and the 16-entry observation of our environment
            for that scene, and returns its normalized strategy. Default: a
            fast-mode :class:`agents.GTPAgent`. One copy (``copy.deepcopy``) is
            kept per threat car, so each game is warm-started from its own
            previous equilibrium.
        scenario: our scenario (default :func:`~agents.highway.scenario.highway_scenario`).
        route: the ego's route (``"left"``, ``"straight"``, ``"right"``); None:
            the route highway-env planned for the ego (or its ``destination``).
        n_threats: games solved per decision (one per car, most threatening first).
        window: tracking window of the planned speed [s] (None: the held period,
            clipped to [0.5, 1] s).
        follow_leader: cap the plan with highway-env's IDM behind a car ahead.
        right_of_way: a threat with highway-env's right of way keeps its speed
            limit in the game instead of negotiating (see
            :func:`~agents.highway.threats.threat_scene`); False plays the paper's
            symmetric game with every car.
        shield: check the plans in highway-env's geometry (above); False drives
            the agent's plan with the best worst-case payoff, unchecked.
        margin: time separation the shield asks for [s].
        merge_margin: time separation asked for from a car merging into the ego's exit
            lane, when larger than ``margin`` [s].
        stop_decel: hardest braking a yield plan may ask for [m/s^2].
        steady_prediction: the shield also predicts each threat at its current
            speed (the window it occupies is the union of both predictions).
        actuator: the :class:`Actuator` (default settings if None).
        threat_model: how the shield predicts each threat: ``"sim"`` (default, issue 21)
            by highway-env's own road rolled forward without the ego
            (:func:`~agents.highway.simulate.road_rollout`: every car's IDM and the
            regulation's stops and starts, ``sim_horizon`` seconds, then at its speed
            limit), instead of its game; besides its game:
            ``"idm"`` by highway-env's own IDM, free towards its speed limit and as it
            drives now behind the car ahead (:func:`~agents.highway.predict.idm_arc_lengths`);
            ``"steady"`` at its current speed (with ``steady_prediction``, the model
            before issue 21).
        sim_horizon: length of the ``"sim"`` rollout [s].
        agent_preference: margin by which the agent's own plan wins near-ties among the
            safe plans (:meth:`_choose`) [-].
        sequences: the shield also considers every short sequence of highway-env
            actions (:func:`~agents.highway.plans.action_sequences`): plans the ego
            drives exactly, the first action sent as it is.
        bodies: the body check of :mod:`agents.highway.footprint` (every car's box as
            the road's rollout moves it, against the ego's box on its route, the car ahead
            included): ``"both"`` (default) besides the lane strips, ``"only"`` instead of
            them within the rollout (the strips check the plan after it), None: the lane
            strips alone (the third round of issue 21).
        leader_cap: ``"closing"`` (default, with the body check): a car ahead caps the plan
            by its IDM unless it is faster than the ego and the plan's end (the gap opens;
            the body check keeps the plan off it); ``"idm"``: whenever its IDM asks to slow
            down or the plan ends faster than it (the third round; always without the body
            check).

    Attributes:
        last: the last :class:`Decision`.
        decisions: every decision of the current episode.
    """

    def __init__(
        self,
        agent: Any | None = None,
        scenario: ScenarioConfig | None = None,
        route: str | None = None,
        n_threats: int = 2,
        window: float | None = None,
        follow_leader: bool = True,
        right_of_way: bool = True,
        shield: bool = True,
        margin: float = 0.25,
        stop_decel: float = 5.0,
        steady_prediction: bool = True,
        actuator: Actuator | None = None,
        sequences: bool = True,
        threat_model: str = "sim",
        sim_horizon: float = SIM_HORIZON,
        agent_preference: float = AGENT_PREFERENCE,
        merge_margin: float = 0.5,
        bodies: str | None = "both",
        leader_cap: str = "closing",
    ) -> None:
        if n_threats < 1:
            raise ValueError(f"n_threats must be at least 1, got {n_threats}")
        if route is not None and route not in DESTINATION:
            raise ValueError(f"route must be one of {tuple(DESTINATION)} or None, got {route!r}")
        self.prototype = agent if agent is not None else default_gtp_agent()
        self.cfg = scenario if scenario is not None else highway_scenario()
        self.n_threats = int(n_threats)
        self.window = window
        self.follow_leader = follow_leader
        self.right_of_way = right_of_way
        self.shield = shield
        self.margin = float(margin)
        self.stop_decel = float(stop_decel)
        self.steady_prediction = steady_prediction
        self.actuator = actuator or Actuator()
        self.sequences = sequences
        if threat_model not in ("sim", "idm", "steady"):
            raise ValueError(f"threat_model must be 'sim', 'idm' or 'steady', got {threat_model!r}")
        self.threat_model = threat_model
        self.sim_horizon = float(sim_horizon)
        self.agent_preference = float(agent_preference)
        self.merge_margin = float(merge_margin)
        if bodies not in (None, "both", "only"):
            raise ValueError(f"bodies must be None, 'both' or 'only', got {bodies!r}")
        if bodies is not None and threat_model != "sim":
            raise ValueError(f"bodies={bodies!r} needs threat_model='sim', got {threat_model!r}")
        self.bodies = bodies
        if leader_cap not in ("idm", "closing"):
            raise ValueError(f"leader_cap must be 'idm' or 'closing', got {leader_cap!r}")
        if leader_cap == "closing" and not (shield and bodies):
            leader_cap = "idm"  # without the body check the IDM cap is the only guard
        self.leader_cap = leader_cap
        self._rollout: tuple[np.ndarray, dict] | None = None
        self._bodies: dict[int, tuple[Any, Threat | None]] = {}
        self._road: Any = None
        self._route = EgoRoute(route)
        self._agents: dict[tuple, tuple[Any, Any]] = {}
        self._strips: list[Strip | None] = []
        self._seed: int | None = None
        self.last: Decision | None = None
        self.decisions: list[Decision] = []

    def diagnosis(self, period: float = 1.0) -> dict[str, Any]:
        """:func:`wait_diagnosis` of the current episode's decisions."""
        return wait_diagnosis(self.decisions, period)

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: forget the games and the ego's route."""
        self._seed = seed
        self._agents = {}
        self._route = EgoRoute(self._route.route)
        self.last = None
        self.decisions = []

    @staticmethod
    def _game_key(threat: Threat | None, scene: Scene) -> tuple:
        """What makes two decisions the same game: the car, its route and both strategy boxes."""
        if threat is None:
            return ("nobody",)
        box = scene.config.box("opponent")
        return (id(threat.vehicle), threat.path.arm, threat.path.dest, box.v_c.low, box.v_c.high)

    def _agent_for(self, key: tuple, vehicle: Any) -> Any:
        """The agent copy that plays game ``key`` (a fresh one for a new game)."""
        held = self._agents.get(key)
        if held is None or held[0] is not vehicle:  # holding the car keeps its id() unique
            agent = copy.deepcopy(self.prototype)
            agent.reset(seed=self._seed)
            self._agents[key] = held = (vehicle, agent)
        return held[1]

    def _solve(self, scene: Scene, key: tuple, vehicle: Any) -> tuple[np.ndarray, np.ndarray]:
        """The agent's strategy (6,) in ``scene`` and its prediction of the opponent's (6,)."""
        agent = self._agent_for(key, vehicle)
        obs, info = scene_observation(scene), {"agent": "ego", "scene": scene}
        try:
            action = agent.act(obs, info)
        except ValueError:  # a warm start that no longer fits the game: solve afresh
            agent.reset(seed=self._seed)
            action = agent.act(obs, info)
        low, high = agent_bounds(scene.config, "ego")
        a = np.clip(np.asarray(action, dtype=np.float64), -1.0, 1.0)
        eq = getattr(agent, "last_equilibrium", None)
        opp = (
            np.asarray(eq.opponent, dtype=np.float64)
            if eq is not None
            else scene.nominal("opponent")
        )
        o_low, o_high = agent_bounds(scene.config, "opponent")
        return action_to_strategy(a, low, high), np.clip(opp, o_low, o_high)

    def _check(
        self, cands: list[Candidate], checks: list[tuple[Scene, Threat | None, np.ndarray]]
    ) -> None:
        """Fill each candidate's payoff and shield separation in every checked game.

        Also keeps, per game, the threat's predicted occupancy of the ego's strip
        and the ego's strip in highway-env arc length (``self._strips``).
        """
        model = [c for c in cands if c.strategy is not None]
        self._strips = []
        for scene, threat, opp in checks:
            if model:
                pay, _, opp_tr = evaluate(scene, np.stack([c.strategy for c in model]), opp[None])
                q = iter(pay.ego.Q[:, 0])
            else:
                opp_tr = rollout_agent(scene, "opponent", opp[None])
            strip = None
            if threat is not None:
                cf = threat.conflict
                # merging into the ego's exit lane: past the merge the car behind follows
                # the one ahead by IDM, so only the merge itself is checked
                # **[choice: highway-merge-check]**
                merge = threat.path.dest == self._route.path.dest
                stretch = MERGE_STRETCH if merge else MAX_STRETCH
                o_clear = min(cf.hw_other_clear, cf.hw_other + stretch)
                # the threat as predicted in its game, and at its current speed
                # **[choice: highway-threat-speed]**:
                # a car with the right of way may still be slowed down by a third car
                o_win = occupancy_window(
                    opp_tr.t, opp_tr.s[0] - cf.shift_other, cf.hw_other, o_clear
                )
                if self.threat_model == "sim":
                    # highway-env's road rolled forward without the ego (simulate.py): its
                    # regulation's stops and starts included; the game's prediction, a car
                    # that never stops, is left out **[choice: highway-rollout-only]**
                    s_pred = rollout_arc_lengths(
                        threat.path,
                        self._rollout[0],
                        self._rollout[1][id(threat.vehicle)],
                        opp_tr.t,
                        threat.speed_limit,
                    )
                    o_win = occupancy_window(opp_tr.t, s_pred, cf.hw_other, o_clear)
                elif self.threat_model == "idm":
                    # highway-env's own driver model: free towards its speed limit, and as
                    # it drives now behind the car ahead (agents/highway/predict.py)
                    for mode in ("free", "now"):
                        s_pred = idm_arc_lengths(
                            self._road, threat.vehicle, threat.s, opp_tr.t, mode
                        )
                        o_win = window_union(
                            o_win, occupancy_window(opp_tr.t, s_pred, cf.hw_other, o_clear)
                        )
                elif self.steady_prediction:
                    steady = scene.nominal("opponent")
                    steady[V_C] = scene.opponent.v
                    st_tr = rollout_strategies(
                        scene.config,
                        "opponent",
                        steady[None],
                        scene.opponent.s,
                        scene.opponent.v,
                        check=False,
                    )
                    o_win = window_union(
                        o_win,
                        occupancy_window(
                            st_tr.t, st_tr.s[0] - cf.shift_other, cf.hw_other, o_clear
                        ),
                    )
                if merge and o_win is not None and self.merge_margin > self.margin:
                    # the ego then follows it by IDM (1.5 s time gap): a close merge
                    # brakes the ego inside the box, in the way of the next car (issue 21,
                    # dev seeds 1003 and 1037) **[choice: highway-merge-margin]**
                    extra = self.merge_margin - self.margin
                    o_win = (o_win[0] - extra, o_win[1] + extra)
                strip = (o_win, cf.hw_ego, min(cf.hw_ego_clear, cf.hw_ego + stretch))
                if self.bodies == "only":  # the bodies within the rollout, the strips after it
                    strip = (*strip, float(self._rollout[0][-1]))
            self._strips.append(strip)
            for c in cands:
                c.Q.append(float(next(q)) if c.strategy is not None else np.nan)
                c.separation.append(check_separation(strip, c.t, c.s_hw))
        # the body check: every car's box against the ego's, within the rollout
        for fp, _ in self._bodies.values():
            self._strips.append(fp)
            for c in cands:
                c.Q.append(np.nan)
                c.separation.append(fp.separation(c.t, c.s_hw))

    def _footprints(
        self, path: Any, s_ego: float, cars: list[Any], threats: list[Threat]
    ) -> dict[int, tuple[Any, Threat | None]]:
        """The body check's footprint of each car (:func:`~agents.highway.footprint.footprints`)
        with its threat (None: not a crossing car), by ``id`` of the car.

        Cars of the ego's arm behind it are left out: the rollout without the ego drives
        them through its place, highway-env's IDM keeps them behind it.
        """
        times, states = self._rollout
        keep = {}
        for v in cars:
            ad = vehicle_route(v)
            if ad is not None and ad[0] == path.arm and path.locate(v.position)[0] < s_ego:
                continue
            keep[id(v)] = states[id(v)]
        by_car = {id(th.vehicle): th for th in threats}
        fps = footprints(path, s_ego, times, keep)
        return {k: (fp, by_car.get(k)) for k, fp in fps.items()}

    def _separate(self, cands: list[Candidate]) -> None:
        """Fill the shield separation of plans outside the games (yield plans, sequences)
        against the strips of the last :meth:`_check`."""
        for c in cands:
            c.Q.extend([np.nan] * len(self._strips))
            c.separation.extend(check_separation(st, c.t, c.s_hw) for st in self._strips)

    def act(self, env: gym.Env) -> Any:
        """Decide the ego's highway-env action now (see the class docstring)."""
        t0 = time.perf_counter()
        u = env.unwrapped
        ego = u.vehicle
        v_ego = float(ego.speed)
        path, s_ego, _, _ = self._route.update(u, self.cfg)
        t_win = window_grid(u, self.window, self.cfg.time.dt)
        threats = find_threats(u.road, ego, path, self._route.geometry, s_ego)
        self._road = u.road
        self._bodies = {}
        if self.threat_model == "sim" and (threats or (self.shield and self.bodies)):
            dt = 1.0 / float(u.config["simulation_frequency"])
            cars = [th.vehicle for th in threats]
            if self.shield and self.bodies:
                cars = [v for v in u.road.vehicles if v is not ego]
            self._rollout = road_rollout(u.road, ego, cars, self.sim_horizon, dt)
            if self.shield and self.bodies:
                self._bodies = self._footprints(path, s_ego, cars, threats)
        leading: list[Threat | None] = list(threats[: self.n_threats]) or [None]
        # one game per leading threat: the agent's plan there and its prediction of the threat
        games, strategies, t_agent, live = [], [], 0.0, set()
        for threat in leading:
            scene = threat_scene(
                self.cfg,
                path.route,
                s_ego,
                v_ego,
                threat,
                float(u.time),
                right_of_way=self.right_of_way,
            )
            key = self._game_key(threat, scene)
            live.add(key)
            ta = time.perf_counter()
            strategy, opp = self._solve(scene, key, None if threat is None else threat.vehicle)
            t_agent += time.perf_counter() - ta
            games.append((scene, threat, opp))
            strategies.append(strategy)
        self._agents = {k: a for k, a in self._agents.items() if k in live}
        # the shield also checks the threats without a game, predicted as the scene's nominal
        checks = list(games)
        if self.shield:
            for threat in threats[self.n_threats :]:
                scene = threat_scene(
                    self.cfg,
                    path.route,
                    s_ego,
                    v_ego,
                    threat,
                    float(u.time),
                    right_of_way=self.right_of_way,
                )
                checks.append((scene, threat, scene.nominal("opponent")))
        # candidate plans, each rolled out in its own game: its speed profile in time
        plans = [("agent", st, g) for st, g in zip(strategies, games, strict=True)]
        if self.shield:
            go = games[0][0].nominal("ego")
            go[V_C] = agent_bounds(games[0][0].config, "ego")[1][V_C]
            plans.append(("go", go, games[0]))
        cands = []
        for src, st, (scene, threat, _) in plans:
            tr = rollout_agent(scene, "ego", st[None, :])
            shift = threat.conflict.shift_ego if threat is not None else 0.0
            cands.append(Candidate(src, tr.t, tr.v[0], tr.s[0] - shift, st))
        self._check(cands, checks)
        if self.shield:
            t = cands[0].t
            launch = launch_profile(u, t, self.cfg.ego.vehicle.a_max, self.cfg.safety.v_max)
            extra = yield_plans(s_ego, v_ego, t, launch, self._strips, self.margin, self.stop_decel)
            if self.sequences:
                extra += action_sequences(
                    u, t, s_ego, self.cfg.ego.vehicle.a_max, self.cfg.safety.v_max
                )
            self._separate(extra)
            cands += extra
        chosen = self._choose(cands, path.offsets[2] + ARRIVE_DISTANCE)
        c = cands[chosen]
        v_plan = np.interp(t_win, c.t, c.v)
        state = leader_state(u, path, s_ego) if self.follow_leader else None
        lead = None if state is None else state[0]
        opening = False
        # a car ahead caps the plan by its IDM, unless the IDM does not ask to slow down and
        # the plan ends no faster than that car: the gap then does not close (issue 21: a
        # mild positive IDM acceleration held the ego at IDLE, 4.5 m/s, behind a car that
        # merged ahead at 8 m/s) **[choice: highway-leader-cap]**
        if lead is not None and (lead < 0.0 or float(v_plan[-1]) > state[1]):
            # with the body check the car ahead is in the shield: a car ahead faster than the
            # ego and than the plan's end opens the gap, its IDM's braking only keeps its
            # time gap (issue 21, dev seed 1106: SLOWER behind a car merged ahead at 8 m/s
            # stopped the ego in the merge, in the way of the next car)
            # **[choice: highway-leader-open-gap]**
            opening = self.leader_cap == "closing" and state[1] > max(v_ego, float(v_plan[-1]))
            if not opening:
                v_plan = np.minimum(v_plan, np.maximum(v_ego + lead * t_win, 0.0))
        cap = None if lead is None or opening else lead
        allowed = None
        if self.shield and isinstance(u.action_type, DiscreteMetaAction):
            # a car ahead caps the distance only when its IDM asks for firm braking: below
            # that, SLOWER (a 4.5 m/s step) would serve a mild deceleration far too much
            firm = cap is not None and cap < -LEAD_FIRM_BRAKE
            d_max = distance_travelled(v_plan, t_win) if firm else None
            allowed = safe_meta_actions(
                Actuator.meta_responses(u, t_win),
                c,
                s_ego,
                t_win,
                d_max,
                self._strips,
                self.margin,
                self.stop_decel,
                self.cfg.safety.v_max,
            )
        capped = cap is not None and bool(np.any(v_plan < np.interp(t_win, c.t, c.v) - 1e-9))
        if c.source == "sequence" and not capped:  # a plan of highway-env actions: its first
            if isinstance(u.action_type, DiscreteMetaAction):
                action = int(c.first)
            else:
                action = self.actuator.action(u, path, accel=float(c.first))
        else:
            action = self._track(u, path, c, cands, capped, t_win, v_plan, allowed)
        self.last = Decision(
            time=float(u.time),
            s_ego=s_ego,
            v_ego=v_ego,
            threats=threats,
            scenes=[g[0] for g in games],
            strategies=strategies,
            candidates=cands,
            chosen=chosen,
            t=t_win,
            v_plan=v_plan,
            leader_accel=lead,
            action=action,
            wall_time=time.perf_counter() - t0,
            agent_time=t_agent,
            checked=[ch[1] for ch in checks] + [th for _, th in self._bodies.values()],
            margin=self.margin,
        )
        self.decisions.append(self.last)
        return action

    def _track(
        self,
        u: Any,
        path: Any,
        plan: Candidate,
        cands: list[Candidate],
        capped: bool,
        t_win: np.ndarray,
        v_plan: np.ndarray,
        allowed: set[int] | None,
    ) -> Any:
        """The action that drives ``plan`` (not a sequence of highway-env actions).

        With meta actions and an uncapped plan: the first action of the safe sequence of
        highway-env actions whose distance tracks the plan's best over
        :data:`TRACK_HORIZON` (least squares), when the shield allows it
        **[choice: highway-track-by-sequence]**; a meta action held for one second tracks a smooth
        speed-up only roughly (issue 21: from 3.7 m/s, IDLE's 4.4 m/s after a second was
        closer to a plan reaching 6.7 m/s than FASTER's 8.1 m/s, and the next second started
        from behind again). Otherwise the action whose response tracks the window's plan.
        """
        if isinstance(u.action_type, DiscreteMetaAction) and not capped and self.sequences:
            seqs = [
                c
                for c in cands
                if c.source == "sequence"
                and c.safe(self.margin)
                and (not allowed or int(c.first) in allowed)
            ]
            if seqs:
                m = plan.t <= TRACK_HORIZON + 1e-9
                best = min(seqs, key=lambda c: float(np.sum((c.s_hw[m] - plan.s_hw[m]) ** 2)))
                return int(best.first)
        return self.actuator.action(u, path, profile=(t_win, v_plan), allowed=allowed)

    def _choose(self, cands: list[Candidate], s_goal: float | None = None) -> int:
        """Index of the plan to drive (see the class docstring).

        Without the shield: the agent's plan with the best worst-case payoff.
        With it, among the plans that pass: the one that reaches ``s_goal`` (where
        highway-env counts the ego as arrived, highway-env arc length [m]) first,
        the plans that do not reach it within the horizon ranked after them by
        eq. 6's efficiency index ``|V_max - mean v| / V_max``; an agent plan wins
        ties within :data:`AGENT_PREFERENCE` (of the horizon, resp. of the index).
        The shield stands in for the safety terms. If none passes: the plan with
        the largest separation.
        """
        agent = [i for i, c in enumerate(cands) if c.source == "agent"]
        if not self.shield:
            return min(agent, key=lambda i: max(cands[i].Q))
        v_max = self.cfg.safety.v_max
        safe = [i for i, c in enumerate(cands) if c.safe(self.margin)]
        if safe:

            def score(i: int) -> tuple[float, float, float]:
                c = cands[i]
                bonus = self.agent_preference if c.source == "agent" else 0.0
                q = max(c.Q) if c.source == "agent" else np.inf
                if s_goal is not None and c.s_hw[-1] >= s_goal:
                    t_arrive = float(np.interp(s_goal, c.s_hw, c.t)) / float(c.t[-1])
                    return (0.0, t_arrive - bonus, q)
                # progress of the plan over the horizon (the mean of its arc length), so that
                # of two plans that cover the same distance the one closer to the conflict wins
                ahead = float(np.mean(c.s_hw - c.s_hw[0])) / (v_max * float(c.t[-1]))
                return (1.0, -ahead - bonus, q)

            return min(safe, key=score)
        return max(range(len(cands)), key=lambda i: min(cands[i].separation))
