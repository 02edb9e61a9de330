"""The scene: both vehicles' states at one instant, and payoff evaluation from it.

A :class:`Scene` is what model-based agents (the GTP-UDrive solver) receive
from the environment (``env.scene``, ``info[agent]["scene"]``): the scenario
and, per vehicle, its arc length along its path (0 at p1, negative before),
its speed and, once it has entered its curve, the waypoints it is committed to.
:func:`evaluate` rolls out batches of strategies from the scene and returns
:func:`gtp_env.model.payoff.payoff_matrix` of them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gtp_env.config import AGENTS, ScenarioConfig
from gtp_env.model.frozen import frozen
from gtp_env.model.payoff import Payoffs, payoff_matrix
from gtp_env.model.rollout import SpeedProfiles, Trajectory, plan_strategies, rollout_strategies
from gtp_env.model.strategy import WAYPOINTS, agent_bounds, check_strategies, nominal_strategy


@dataclass(frozen=True)
class VehicleState:
    """One vehicle's state along its path."""

    s: float
    """Arc length of the centre along the path, 0 at p1 (the stop line), negative before [m]."""
    v: float
    """Speed [m/s]."""
    waypoints: tuple[float, float, float, float] | None = None
    """(x2, y2, x3, y3) the vehicle is committed to once in its curve, else None [m]."""

    def __reduce__(self) -> tuple:
        return VehicleState, (self.s, self.v, self.waypoints)


@dataclass(frozen=True)
class Scene:
    """Both vehicles' states at ``time`` seconds into the episode."""

    config: ScenarioConfig
    ego: VehicleState
    opponent: VehicleState
    time: float = 0.0

    def __copy__(self) -> Scene:
        return self

    def __deepcopy__(self, memo: dict) -> Scene:
        """A scene is an immutable value: copies are the object itself (as the config's)."""
        return self

    def __reduce__(self) -> tuple:
        """Pickled by its constructor's arguments (the configuration pickles compactly:
        :meth:`gtp_env.config.ScenarioConfig.__reduce__`)."""
        return Scene, (self.config, self.ego, self.opponent, self.time)

    def vehicle(self, agent: str) -> VehicleState:
        if agent not in AGENTS:
            raise ValueError(f"unknown agent {agent!r}; expected one of {AGENTS}")
        return self.ego if agent == "ego" else self.opponent

    def nominal(self, agent: str) -> np.ndarray:
        """The agent's nominal strategy from this scene (cruise at its current speed), (6,)."""
        st = self.vehicle(agent)
        s = nominal_strategy(self.config, agent, st.v)
        if st.waypoints is not None:
            s[WAYPOINTS] = st.waypoints
        return s


def initial_scene(cfg: ScenarioConfig, rng: np.random.Generator | int | None = None) -> Scene:
    """Initial scene: distances and speeds fixed or sampled from the scenario's ranges."""
    rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    # the dataclasses built without their __init__ (gtp_env.model.frozen): this runs at every reset
    ego, opponent = (
        frozen(VehicleState, s=-p.distance.sample(rng), v=p.speed.sample(rng), waypoints=None)
        for p in (cfg.ego, cfg.opponent)
    )
    return frozen(Scene, config=cfg, ego=ego, opponent=opponent, time=0.0)


def committed(scene: Scene, agent: str, strategies: np.ndarray, check: bool = True) -> np.ndarray:
    """Validated strategies (N, 6) with the waypoints replaced by the committed ones, if any.

    ``check=False`` skips the validation, for strategies known to lie in the agent's box
    (the solver's, which it clips there): a float64 array of shape (N, 6) is expected.
    """
    if check:
        low, high = agent_bounds(scene.config, agent)
        s = check_strategies(strategies, low, high, name=f"{agent} strategies")
    else:
        s = np.atleast_2d(strategies)
    wp = scene.vehicle(agent).waypoints
    if wp is not None:
        s = s.copy()
        s[:, WAYPOINTS] = wp
    return s


def rollout_agent(
    scene: Scene, agent: str, strategies: np.ndarray, n_steps: int | None = None
) -> Trajectory:
    """Roll ``agent``'s strategies (N, 6) out from the scene."""
    st = scene.vehicle(agent)
    s = committed(scene, agent, strategies)
    return rollout_strategies(scene.config, agent, s, st.s, st.v, n_steps=n_steps, check=False)


def plan_agent(
    scene: Scene, agent: str, strategies: np.ndarray, check: bool = True
) -> SpeedProfiles:
    """The paths and speed profiles of ``agent``'s strategies (N, 6) from the scene: the
    first stage of :func:`rollout_agent` (``trajectory_of(scene.config, agent, plan)``
    completes it to the same trajectories). ``check``: as :func:`committed`."""
    st = scene.vehicle(agent)
    s = committed(scene, agent, strategies, check)
    return plan_strategies(scene.config, agent, s, st.s, st.v, check=False)


def evaluate(
    scene: Scene,
    ego_strategies: np.ndarray,
    opponent_strategies: np.ndarray,
    n_steps: int | None = None,
) -> tuple[Payoffs, Trajectory, Trajectory]:
    """Payoffs of N ego strategies against M opponent strategies played from ``scene``.

    Returns:
        ``(payoffs, ego_trajectories, opponent_trajectories)``; payoff arrays are (N, M).
    """
    ego = rollout_agent(scene, "ego", ego_strategies, n_steps)
    opp = rollout_agent(scene, "opponent", opponent_strategies, n_steps)
    return payoff_matrix(ego, opp, scene.config), ego, opp
