"""Typed, validated scenario configuration.

One frozen dataclass tree holds everything the model needs: the road, the
vehicles, Table I of the paper, the payoff weights, the strategy boxes per
route, the time grid and the initial conditions. YAML files in
``configs/scenarios/`` only store it; :func:`load_scenario` reads one, applies
overrides and validates every value. A bad or unknown key is refused with its
dotted path and what was expected::

    >>> load_scenario("default", time={"dt": -1})
    Traceback (most recent call last):
    ...
    gtp_env.config.ConfigError: scenario.time.dt must be a positive number [s], got -1

Waypoint coordinates are in the vehicle's *canonical frame* (the frame in which
it approaches from the south, driving north on the lane ``x in [0, l]``), with
``y`` measured from the stop line (``y - R``), so a box stays valid when ``R``
changes.
"""

from __future__ import annotations

import dataclasses
import math
import pickle
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

ROUTES = ("left", "straight", "right")
STRATEGY_SPACES = ("waypoints+speed", "waypoints")
"""What a player chooses (:attr:`ScenarioConfig.strategy_space`)."""
APPROACHES = ("south", "north", "east", "west")
AGENTS = ("ego", "opponent")
MAX_DISTANCE = 200.0
"""Largest initial distance before p1 (the modelled approach is 250 m long) [m]."""
MAX_STEPS = 100_000
"""Largest number of time steps of the horizon (``horizon / dt``): every rollout holds them."""
MIN_ACCELERATION = 0.1
"""Smallest ``a_max``, ``b_max`` and ``a_lat_max`` [m/s^2] (the speed plan's grid of braking
distances grows as 1 / b_max)."""

SCENARIO_PACKAGE = "gtp_env.scenarios"
"""Data package of the shipped scenario files (``pyproject.toml`` maps the repository's
``configs/scenarios/`` onto it, for the editable install and the wheel alike)."""
SCENARIO_DIR = Path(resources.files(SCENARIO_PACKAGE))
"""Folder of the shipped scenario files ``<name>.yaml``, where :data:`SCENARIO_PACKAGE` is
installed."""


class ConfigError(ValueError):
    """A scenario value is missing, unknown or out of range."""


# --------------------------------------------------------------------------- #
# Sections
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class RoadConfig:
    """Two crossing two-way roads, one lane per direction (DESIGN.md section 2)."""

    lane_width: float = 3.5
    """Lane width l [m] (Table I)."""
    R: float = 80.0
    """Distance from the origin to the stop line, where the turn starts (p1 = (l/2, R)) [m] (Table I)."""


@dataclass(frozen=True)
class VehicleConfig:
    """Vehicle body and limits (Table I and DESIGN.md section 5)."""

    length: float = 3.9
    """Vehicle length L_v [m] (Table I)."""
    width: float = 1.9
    """Vehicle width [m] (the paper's l_v, called wheelbase there, used as the width in eq. 12)."""
    kappa_max: float = 0.3
    """Largest admissible path curvature [1/m]."""
    a_max: float = 2.0
    """Largest acceleration [m/s^2]."""
    b_max: float = 4.0
    """Largest braking deceleration [m/s^2]."""
    a_lat_max: float = 3.0
    """Lateral acceleration cap, v <= sqrt(a_lat_max / |kappa|) [m/s^2]."""


@dataclass(frozen=True)
class SafetyConfig:
    """Safety parameters of eqs. 9-12 and Table I."""

    ttc: float = 2.0
    """Time to collision stretching the safety ellipse, D = L_v/2 + TTC * v (eq. 12) [s]."""
    d_safe: float = 0.2
    """Lateral safety distance, d = width/2 + d_safe (eq. 12) [m]."""
    v_max: float = 13.0
    """Speed limit V_max of eq. 6 and upper bound of the cruise speed [m/s]."""
    g_crit: float = 1.0
    """Critical gap G_crit of eq. 9 [m]."""


@dataclass(frozen=True)
class PayoffConfig:
    """Weights of eq. 13 and the penalty of eq. 16."""

    w_safe: float = 0.5
    """Weight w1 of the safety indicator (eq. 13) [-]."""
    w_eff: float = 0.5
    """Weight w2 of the efficiency indicator (eq. 13) [-]."""
    penalty_lambda: float = 1e3
    """Penalty coefficient lambda of eq. 16 [-] (Table I)."""
    infeasible_violation: float = 10.0
    """Constraint value C given to a strategy whose path cannot be built [-]."""
    off_road_scale: float = 1.0
    """Off-road distance that counts as a violation of 1 [m]."""


@dataclass(frozen=True)
class TimeConfig:
    """The rollout's time grid (DESIGN.md section 5)."""

    dt: float = 0.05
    """Rollout step [s]."""
    horizon: float = 12.0
    """Horizon T_h of a rollout: of the one-shot game, and of each decision's game in the
    receding-horizon environment, which looks T_h ahead of the decision [s]."""
    decision_interval: float = 0.5
    """Time between two decisions in the receding-horizon environment [s]."""
    episode_duration: float = 30.0
    """Longest receding-horizon episode: truncated at this time if the vehicles have not
    both cleared the intersection (or collided) [s]. One-shot episodes cover T_h."""

    @property
    def n_steps(self) -> int:
        """Number of steps of the grid (points minus one)."""
        return int(round(self.horizon / self.dt))

    @property
    def episode_steps(self) -> int:
        """Number of time steps of the longest receding-horizon episode."""
        return int(round(self.episode_duration / self.dt))

    @property
    def grid(self) -> np.ndarray:
        """Time grid t_0 = 0, ..., t_n = horizon [s], shape (n_steps + 1,)."""
        return np.arange(self.n_steps + 1) * self.dt


@dataclass(frozen=True)
class Interval:
    """A fixed value (low == high) or a range sampled uniformly with the episode seed."""

    low: float
    high: float

    @property
    def fixed(self) -> bool:
        return self.low == self.high

    def sample(self, rng: np.random.Generator) -> float:
        low, high = self.low, self.high
        if low == high:
            return low
        # rng.uniform(low, high), bit for bit (numpy draws low + (high - low) * random()),
        # at a third of its cost: it runs at every reset
        return low + (high - low) * rng.random()


@dataclass(frozen=True)
class StrategyBox:
    """Bounds of one route's strategy (DESIGN.md section 3), canonical frame.

    ``x2, x3`` are canonical x [m]; ``y2, y3`` are metres past the stop line
    (canonical y - R); ``v_c`` the cruise speed [m/s]; ``tau`` the wait at the
    stop line [s]. ``nominal`` is the lane-centre path (x2, y2, x3, y3) of the
    nominal strategy, which cruises at the initial speed and never waits.
    """

    x2: Interval
    y2: Interval
    x3: Interval
    y3: Interval
    v_c: Interval
    tau: Interval
    nominal: tuple[float, float, float, float]

    @property
    def low(self) -> np.ndarray:
        """Lower corner (x2, y2, x3, y3, v_c, tau), shape (6,)."""
        return np.array([getattr(self, k).low for k in STRATEGY_KEYS])

    @property
    def high(self) -> np.ndarray:
        """Upper corner (x2, y2, x3, y3, v_c, tau), shape (6,)."""
        return np.array([getattr(self, k).high for k in STRATEGY_KEYS])


STRATEGY_KEYS = ("x2", "y2", "x3", "y3", "v_c", "tau")


@dataclass(frozen=True)
class PlayerConfig:
    """One player: where it comes from, where it goes, how it starts."""

    approach: str = "south"
    """Arm the vehicle arrives on: south (drives north), north, east or west."""
    route: str = "left"
    """Manoeuvre: left, straight or right."""
    distance: Interval = field(default_factory=lambda: Interval(40.0, 90.0))
    """Initial distance of the vehicle's centre before its turn point p1 (the stop line) [m]."""
    speed: Interval = field(default_factory=lambda: Interval(6.0, 13.0))
    """Initial speed [m/s]."""
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    """Body and limits of this vehicle."""


def _default_boxes() -> dict[str, StrategyBox]:
    iv = Interval
    return {
        "left": StrategyBox(
            x2=iv(-1.0, 1.75), y2=iv(2.5, 5.0), x3=iv(-7.0, -3.5), y3=iv(4.6, 5.9),
            v_c=iv(0.0, 13.0), tau=iv(0.0, 6.0), nominal=(0.4, 3.8, -5.0, 5.25),
        ),
        "straight": StrategyBox(
            x2=iv(1.0, 2.5), y2=iv(2.0, 5.0), x3=iv(1.0, 2.5), y3=iv(5.5, 8.5),
            v_c=iv(0.0, 13.0), tau=iv(0.0, 6.0), nominal=(1.75, 3.5, 1.75, 7.0),
        ),
        "right": StrategyBox(
            x2=iv(2.0, 3.0), y2=iv(0.5, 1.0), x3=iv(3.5, 6.5), y3=iv(1.2, 2.3),
            v_c=iv(0.0, 13.0), tau=iv(0.0, 6.0), nominal=(2.5, 0.75, 5.0, 1.75),
        ),
    }  # fmt: skip


@dataclass(frozen=True)
class ScenarioConfig:
    """A whole scenario: road, players, Table I, payoff, strategy boxes, time grid."""

    name: str = "default"
    """Scenario name."""
    description: str = ""
    """Free text."""
    road: RoadConfig = field(default_factory=RoadConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    payoff: PayoffConfig = field(default_factory=PayoffConfig)
    time: TimeConfig = field(default_factory=TimeConfig)
    ego: PlayerConfig = field(default_factory=PlayerConfig)
    opponent: PlayerConfig = field(
        default_factory=lambda: PlayerConfig(
            approach="north",
            route="straight",
            distance=Interval(60.0, 130.0),
            speed=Interval(8.0, 13.0),
        )
    )
    strategy_boxes: dict[str, StrategyBox] = field(default_factory=_default_boxes)
    """Strategy box of each route (keys: left, straight, right)."""
    strategy_space: str = "waypoints+speed"
    """What a player chooses. ``"waypoints+speed"``: the 6-D strategy, both waypoints and
    the speed plan (v_c, tau) in the route's box, **[choice: speed-plan-strategy]** (DESIGN.md
    section 3).
    ``"waypoints"``: the paper's literal 4-D game, W_p = (x2, y2, x3, y3) only; the speed
    plan cruises at the player's initial speed (its nominal cruise, which must then be one
    number) and never waits: :meth:`box` pins v_c and tau, so the environment, the solver
    and the certificate all play it (an action's v_c and tau entries are then ignored)."""
    players: dict[str, str] = field(default_factory=lambda: {"ego": "gtp", "opponent": "gtp"})
    """Agent names ``gtp-udrive simulate`` plays by default (registry names, see agents)."""

    def __copy__(self) -> ScenarioConfig:
        return self

    def __deepcopy__(self, memo: dict) -> ScenarioConfig:
        """**[choice: config-immutable]** A configuration is an immutable value (nothing
        writes its fields, the dicts included), so copies are the object itself. The
        environment puts the scene, which holds its configuration, in every ``info``, and
        stable-baselines3's ``DummyVecEnv`` deep-copies the infos at every step: copying the
        whole nested configuration each time cost more than the step itself."""
        return self

    def __reduce__(self) -> tuple:
        """**[choice: config-pickle]** Pickled as its plain dict, serialized once per object, and
        unpickled through a per-process table of the configurations already seen, so the
        ``SubprocVecEnv`` workers' infos (each holds the scene and its configuration)
        cross the pipe without pickling the nested dataclasses each time."""
        blob = self.__dict__.get("_pickled")
        if blob is None:  # not a field: eq and hash ignore it
            blob = self.__dict__["_pickled"] = pickle.dumps(self.to_dict(), protocol=4)
        return _unpickle_config, (blob,)

    def player(self, agent: str) -> PlayerConfig:
        """The :class:`PlayerConfig` of ``"ego"`` or ``"opponent"``."""
        if agent not in AGENTS:
            raise ConfigError(f"unknown agent {agent!r}; expected one of {AGENTS}")
        return getattr(self, agent)

    def box(self, agent: str) -> StrategyBox:
        """The strategy box of the route that ``agent`` drives; in the 4-D game
        (``strategy_space = "waypoints"``) with v_c pinned to the initial speed, tau to 0."""
        player = self.player(agent)
        box = self.strategy_boxes[player.route]
        if self.strategy_space == "waypoints":
            cruise = player.speed.low  # one number (checked)
            box = dataclasses.replace(box, v_c=Interval(cruise, cruise), tau=Interval(0.0, 0.0))
        return box

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict, the inverse of :func:`scenario_from_dict`."""
        return _to_plain(self)

    def replace(self, **overrides: Any) -> ScenarioConfig:
        """A copy with nested overrides applied and validated (as :func:`load_scenario`)."""
        return scenario_from_dict(_deep_merge(self.to_dict(), overrides))


_UNPICKLED: dict[bytes, ScenarioConfig] = {}
"""Configurations unpickled in this process, by their pickled dict (bounded)."""
_UNPICKLED_MAX = 256


def _unpickle_config(blob: bytes) -> ScenarioConfig:
    """The configuration of :meth:`ScenarioConfig.__reduce__`'s ``blob`` (validated when
    first seen; later copies are the same immutable object)."""
    cfg = _UNPICKLED.get(blob)
    if cfg is None:
        cfg = scenario_from_dict(pickle.loads(blob))  # noqa: S301 (our own pickle's payload)
        if len(_UNPICKLED) >= _UNPICKLED_MAX:
            _UNPICKLED.clear()
        _UNPICKLED[blob] = cfg
        cfg.__dict__["_pickled"] = blob
    return cfg


# --------------------------------------------------------------------------- #
# Validation
# --------------------------------------------------------------------------- #

_UNITS = {
    "lane_width": "m", "R": "m", "length": "m", "width": "m", "kappa_max": "1/m",
    "a_max": "m/s^2", "b_max": "m/s^2", "a_lat_max": "m/s^2", "ttc": "s", "d_safe": "m",
    "v_max": "m/s", "g_crit": "m", "dt": "s", "horizon": "s", "decision_interval": "s",
    "episode_duration": "s",
    "distance": "m", "speed": "m/s", "v_c": "m/s", "tau": "s", "off_road_scale": "m",
}  # fmt: skip
_NONNEGATIVE = {"w_safe", "w_eff", "d_safe", "distance", "speed", "v_c", "tau"}


def _number(value: Any, path: str, key: str) -> float:
    unit = f" [{_UNITS[key]}]" if key in _UNITS else ""
    kind = "a non-negative" if key in _NONNEGATIVE else "a positive"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{path} must be {kind} number{unit}, got {value!r}")
    v = float(value)
    if not math.isfinite(v) or v < 0 or (v == 0 and key not in _NONNEGATIVE):
        raise ConfigError(f"{path} must be {kind} number{unit}, got {value!r}")
    return v


def _interval(value: Any, path: str, key: str, *, signed: bool = False) -> Interval:
    """A number or a two-element list [low, high]."""
    if isinstance(value, Mapping) and set(value) == {"low", "high"}:
        value = [value["low"], value["high"]]
    if isinstance(value, (list, tuple)):
        if len(value) != 2:
            raise ConfigError(f"{path} must be a number or a list [low, high], got {value!r}")
        lo, hi = (_coord(v, f"{path}[{i}]") if signed else _number(v, f"{path}[{i}]", key)
                  for i, v in enumerate(value))  # fmt: skip
        if lo > hi:
            raise ConfigError(f"{path} must have low <= high, got [{lo}, {hi}]")
        return Interval(lo, hi)
    v = _coord(value, path) if signed else _number(value, path, key)
    return Interval(v, v)


def _coord(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{path} must be a finite number [m], got {value!r}")
    return float(value)


def _check_keys(data: Any, cls: type, path: str) -> Mapping[str, Any]:
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path} must be a mapping, got {type(data).__name__}")
    allowed = [f.name for f in fields(cls)]
    for k in data:
        if k not in allowed:
            raise ConfigError(f"{path}.{k} is not a known key; expected one of {allowed}")
    return data


def _section(cls: type, data: Any, path: str) -> Any:
    """Build a section of plain numbers (RoadConfig, VehicleConfig, ...)."""
    data = _check_keys(data, cls, path)
    return cls(**{k: _number(v, f"{path}.{k}", k) for k, v in data.items()})


def _player(data: Any, path: str) -> PlayerConfig:
    data = dict(_check_keys(data, PlayerConfig, path))
    out: dict[str, Any] = {}
    for key, choices in (("approach", APPROACHES), ("route", ROUTES)):
        if key in data:
            if data[key] not in choices:
                raise ConfigError(f"{path}.{key} must be one of {choices}, got {data[key]!r}")
            out[key] = data[key]
    for key in ("distance", "speed"):
        if key in data:
            out[key] = _interval(data[key], f"{path}.{key}", key)
    if "vehicle" in data:
        out["vehicle"] = _section(VehicleConfig, data["vehicle"], f"{path}.vehicle")
    return PlayerConfig(**out)


def _box(data: Any, path: str) -> StrategyBox:
    data = _check_keys(data, StrategyBox, path)
    missing = [k for k in (*STRATEGY_KEYS, "nominal") if k not in data]
    if missing:
        raise ConfigError(f"{path} is missing {missing}")
    vals = {k: _interval(data[k], f"{path}.{k}", k, signed=k in ("x2", "y2", "x3", "y3"))
            for k in STRATEGY_KEYS}  # fmt: skip
    nominal = data["nominal"]
    if not isinstance(nominal, (list, tuple)) or len(nominal) != 4:
        raise ConfigError(f"{path}.nominal must be a list [x2, y2, x3, y3], got {nominal!r}")
    nominal = tuple(_coord(v, f"{path}.nominal[{i}]") for i, v in enumerate(nominal))
    for i, k in enumerate(("x2", "y2", "x3", "y3")):
        if not vals[k].low <= nominal[i] <= vals[k].high:
            raise ConfigError(
                f"{path}.nominal[{i}] = {nominal[i]} lies outside {path}.{k} = "
                f"[{vals[k].low}, {vals[k].high}]"
            )
    return StrategyBox(**vals, nominal=nominal)


def scenario_from_dict(data: Mapping[str, Any], path: str = "scenario") -> ScenarioConfig:
    """Validate a nested mapping (as read from YAML) into a :class:`ScenarioConfig`.

    Keys left out keep the defaults of :class:`ScenarioConfig` (which equal
    ``configs/scenarios/default.yaml``); every value is validated.
    """
    _check_keys(data, ScenarioConfig, path)
    data = _deep_merge(_to_plain(ScenarioConfig()), data)
    out: dict[str, Any] = {}
    for key in ("name", "description"):
        if key in data:
            if not isinstance(data[key], str):
                raise ConfigError(f"{path}.{key} must be a string, got {data[key]!r}")
            out[key] = data[key]
    sections = {"road": RoadConfig, "safety": SafetyConfig, "payoff": PayoffConfig,
                "time": TimeConfig}  # fmt: skip
    for key, cls in sections.items():
        if key in data:
            out[key] = _section(cls, data[key], f"{path}.{key}")
    for key in AGENTS:
        if key in data:
            out[key] = _player(data[key], f"{path}.{key}")
    if "players" in data:
        players = data["players"]
        if not isinstance(players, Mapping) or set(players) - set(AGENTS):
            raise ConfigError(
                f"{path}.players must map 'ego' and 'opponent' to agent names, got {players!r}"
            )
        for k, v in players.items():
            if not isinstance(v, str) or not v:
                raise ConfigError(f"{path}.players.{k} must be an agent name, got {v!r}")
        out["players"] = {**{"ego": "gtp", "opponent": "gtp"}, **players}
    if "strategy_boxes" in data:
        boxes = data["strategy_boxes"]
        if not isinstance(boxes, Mapping):
            raise ConfigError(f"{path}.strategy_boxes must be a mapping, got {boxes!r}")
        merged = {}
        for route, box in boxes.items():
            if route not in ROUTES:
                raise ConfigError(
                    f"{path}.strategy_boxes.{route} is not a known route; expected one of {ROUTES}"
                )
            merged[route] = _box(box, f"{path}.strategy_boxes.{route}")
        out["strategy_boxes"] = merged
    if "strategy_space" in data:
        if data["strategy_space"] not in STRATEGY_SPACES:
            raise ConfigError(
                f"{path}.strategy_space must be one of {STRATEGY_SPACES}, got "
                f"{data['strategy_space']!r}"
            )
        out["strategy_space"] = data["strategy_space"]
    cfg = ScenarioConfig(**out)
    _check_consistency(cfg, path)
    return cfg


def _check_consistency(cfg: ScenarioConfig, path: str) -> None:
    t = cfg.time
    if t.horizon / t.dt > MAX_STEPS:
        raise ConfigError(
            f"{path}.time: horizon / dt = {t.horizon} / {t.dt} is more than {MAX_STEPS} steps"
        )
    if abs(t.n_steps * t.dt - t.horizon) > 1e-9 * t.horizon:
        raise ConfigError(f"{path}.time.horizon = {t.horizon} must be a multiple of dt = {t.dt}")
    if t.episode_duration / t.dt > MAX_STEPS:
        raise ConfigError(
            f"{path}.time: episode_duration / dt = {t.episode_duration} / {t.dt} is more than "
            f"{MAX_STEPS} steps"
        )
    if abs(t.episode_steps * t.dt - t.episode_duration) > 1e-9 * t.episode_duration:
        raise ConfigError(
            f"{path}.time.episode_duration = {t.episode_duration} must be a multiple of "
            f"dt = {t.dt} [s]"
        )
    k = t.decision_interval / t.dt
    if abs(k - round(k)) > 1e-9 or round(k) < 1:
        raise ConfigError(
            f"{path}.time.decision_interval = {t.decision_interval} must be a multiple of dt = {t.dt}"
        )
    w = cfg.payoff
    if w.w_safe > 1 or w.w_eff > 1:
        raise ConfigError(f"{path}.payoff weights must lie in [0, 1] (eq. 13), got {w}")
    for agent in AGENTS:
        p = cfg.player(agent)
        for key in ("a_max", "b_max", "a_lat_max"):
            value = getattr(p.vehicle, key)
            if value < MIN_ACCELERATION:
                raise ConfigError(
                    f"{path}.{agent}.vehicle.{key} = {value} must be at least "
                    f"{MIN_ACCELERATION} [m/s^2]"
                )
        if p.speed.high > cfg.safety.v_max:
            raise ConfigError(
                f"{path}.{agent}.speed = [{p.speed.low}, {p.speed.high}] exceeds "
                f"safety.v_max = {cfg.safety.v_max} [m/s]"
            )
        if p.distance.high > MAX_DISTANCE:
            raise ConfigError(
                f"{path}.{agent}.distance = {p.distance.high} must be at most {MAX_DISTANCE} [m]"
            )
        box = cfg.strategy_boxes[p.route]
        if box.v_c.high > cfg.safety.v_max:
            raise ConfigError(
                f"{path}.strategy_boxes.{p.route}.v_c upper bound {box.v_c.high} exceeds "
                f"safety.v_max = {cfg.safety.v_max} [m/s]"
            )
        if cfg.strategy_space == "waypoints" and not (
            p.speed.fixed and box.v_c.low <= p.speed.low <= box.v_c.high
        ):
            raise ConfigError(
                f"{path}.strategy_space = 'waypoints' cruises at the initial speed: "
                f"{path}.{agent}.speed must be one number inside strategy_boxes.{p.route}.v_c "
                f"= [{box.v_c.low}, {box.v_c.high}] [m/s], got "
                f"{[p.speed.low, p.speed.high] if not p.speed.fixed else p.speed.low}"
            )
    if cfg.ego.approach == cfg.opponent.approach:
        raise ConfigError(
            f"{path}: ego and opponent cannot share the approach {cfg.ego.approach!r}"
        )


# --------------------------------------------------------------------------- #
# Loading
# --------------------------------------------------------------------------- #


def _deep_merge(base: dict[str, Any], overrides: Mapping[str, Any]) -> dict[str, Any]:
    """Merge ``overrides`` into a copy of ``base``; dotted keys ("time.dt") are allowed."""
    out = dict(base)
    for key, value in overrides.items():
        if "." in key:
            head, rest = key.split(".", 1)
            value, key = {rest: value}, head
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = _deep_merge(dict(out[key]), value)
        else:
            out[key] = value
    return out


def available_scenarios() -> list[str]:
    """Names of the shipped scenario files (:data:`SCENARIO_DIR`)."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.yaml"))


def _read_yaml(path: Path) -> dict[str, Any]:
    """The top-level mapping of a YAML file; a ConfigError for unreadable or malformed text."""
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as err:
        raise ConfigError(
            f"scenario file {str(path)!r} is not UTF-8 text (byte {err.start}: {err.reason}); "
            "expected a UTF-8 YAML file"
        ) from None
    except OSError as err:
        raise ConfigError(f"cannot read scenario file {str(path)!r}: {err.strerror}") from None
    try:
        data = yaml.safe_load(text) or {}
    except yaml.YAMLError as err:
        raise ConfigError(
            f"scenario file {str(path)!r} is not valid YAML{_yaml_where(err)}; "
            "expected a YAML mapping of scenario keys"
        ) from None
    if not isinstance(data, Mapping):
        raise ConfigError(f"{path} must hold a mapping at the top level, got {type(data).__name__}")
    return dict(data)


def _yaml_where(err: yaml.YAMLError) -> str:
    """`` at line L, column C: <problem>`` of a YAML error, as far as it is known."""
    mark = getattr(err, "problem_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
    problem = getattr(err, "problem", None)
    return f"{where}: {problem}" if problem else where


def _scenario_path(text: str) -> Path:
    """The YAML file a scenario string names: an existing file, else a shipped name.

    Raises:
        ConfigError: a folder, a missing ``.yaml`` / ``.yml`` file (with the shipped
            name as a hint when its stem is one) or an unknown name.
    """
    path = Path(text)
    if path.is_file():
        return path
    shipped = SCENARIO_DIR / f"{text}.yaml"
    if path.suffix not in (".yaml", ".yml") and shipped.is_file():
        return shipped
    names = available_scenarios()
    if path.is_dir():
        raise ConfigError(f"scenario {text!r} is a folder; expected a YAML file or one of {names}")
    if path.suffix in (".yaml", ".yml"):
        hint = (
            f"did you mean the shipped scenario {path.stem!r}? Give its name, without {path.suffix}"
            if path.stem in names
            else f"expected an existing YAML file or one of {names}"
        )
        raise ConfigError(f"scenario file {text!r} does not exist; {hint}")
    raise ConfigError(
        f"unknown scenario {text!r}; expected a path to a YAML file or one of {names}"
    )


def load_scenario(
    scenario: str | Path | ScenarioConfig | Mapping[str, Any] = "default", **overrides: Any
) -> ScenarioConfig:
    """Load a scenario by name, YAML path, mapping or config, apply overrides and validate.

    Args:
        scenario: a shipped name (:func:`available_scenarios`: ``"default"``, ``"nominal"``,
            ``"case1"``, ``"case2"``), a path to a YAML file, a nested mapping or a
            :class:`ScenarioConfig`.
        **overrides: nested values merged over the scenario, validated as the YAML
            is, e.g. ``time={"dt": 0.1}`` or ``ego={"speed": [6, 8]}``; keys may be
            dotted when passed as a mapping: ``**{"time.dt": 0.1}``.

    Returns:
        The validated, frozen :class:`ScenarioConfig`.

    Raises:
        ConfigError: a ValueError naming the dotted path of the bad key and what was
            expected, or the scenario file that is missing, a folder, not UTF-8 or not YAML.
    """
    if isinstance(scenario, ScenarioConfig):
        data = scenario.to_dict()
    elif isinstance(scenario, Mapping):
        data = dict(scenario)
    else:
        path = _scenario_path(str(scenario))
        data = _read_yaml(path)
        data.setdefault("name", path.stem)
    return scenario_from_dict(_deep_merge(data, overrides))


def _to_plain(obj: Any) -> Any:
    if isinstance(obj, Interval):
        return obj.low if obj.fixed else [obj.low, obj.high]
    if dataclasses.is_dataclass(obj):
        return {f.name: _to_plain(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, dict):
        return {k: _to_plain(v) for k, v in obj.items()}
    if isinstance(obj, tuple):
        return [_to_plain(v) for v in obj]
    return obj
