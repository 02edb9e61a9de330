"""Behaviour fingerprint of the package: proof that a refactor changed nothing in behaviour.

Run it before and after a change and compare the JSON files (``--out``): equal
section hashes mean equal behaviour on everything below. Only public API is used
(``gtp_env.parallel_env`` / ``env`` / ``raw_env``, the ``gymnasium.make`` ids of
``gtp_env.ENV_IDS``, ``gtp_env.load_scenario`` / ``initial_scene`` / ``evaluate`` /
``payoff_matrix``, the ``agents`` package's exports and the command line
``python -m gtp_udrive``), so internal modules can move freely.

Sections (``--quick``: the first only):

- ``transitions``: seeded episodes with seeded random actions over every variant of
  the environments (parallel: both modes x continuous / discrete / mixed actions x
  terminal / dense reward / step payoffs, every scenario, scenario overrides, other
  routes, ``max_cycles``, a custom lattice, clipped actions, resets from given or
  mid-episode scenes, prepared one-shot episodes, rendered frames; AEC; the four
  Gymnasium ids against every cheap opponent, and ``gtp`` on a few episodes). Every
  observation, reward (``repr``, full precision), termination, truncation and info
  (numbers, strings, arrays as bytes; a Scene by its fields) goes into one SHA-256
  per variant; one combined hash and the number of transitions.
- ``api``: ``initial_scene``, ``evaluate`` and ``payoff_matrix`` on lattices of
  strategies, ``agents.solve`` (fast, lattice and a small reference run),
  ``agents.equilibrium_gap`` and ``agents.GTPAgent`` on fixed scenes.
- ``demo`` / ``simulate``: ``gtp-udrive demo --certify-budget 0`` and a few
  ``simulate`` runs: printed text (output folder replaced by ``<out>``) and each
  ``summary.json`` without its wall time.
- ``tournament``: small ``gtp-udrive evaluate`` runs (one-shot with ``gtp``, one-shot
  with the other shipped models, receding with cheap agents and the receding models):
  ``results.csv``, ``results.md`` and ``episodes.csv`` without timing columns.
- ``models``: every ``models/*.zip`` (``agents.SB3Agent``) against the opponent it was
  trained against, on the 20 evaluation scenes of models/README.md: every return, mean
  return and mean ``Q``. The receding models trained against ``gtp`` with
  ``budget_ms=20`` (a time-dependent opponent) play ``gtp`` solved to convergence
  instead, on 5 scenes.

Nothing timed goes into the JSON (section times are printed only), so two runs on
the same machine give identical files. ``environment`` (CPU, library versions) is
recorded but is not part of the hashes; ``sha256`` combines the sections' hashes::

    PYTHONPATH=. python benchmarks/fingerprint.py --out fingerprint.json

About 2 min on the 2-core development machine (the transitions alone, ``--quick``,
30 s); the first run after the code moved also compiles the numba kernels (their
cache is keyed on the files' paths), about a minute more.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import io
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import gymnasium
import numpy as np

import agents
import gtp_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model, package_version  # noqa: E402 (a sibling script)

ROOT = Path(__file__).resolve().parents[1]
"""The repository (``models/``)."""
PACKAGE_ROOT = Path(gtp_env.__file__).resolve().parents[1]
"""Where ``gtp_env`` was imported from: the command-line runs import the same code."""

SKIPPED_FIELDS = frozenset({"wall_time", "wall_time_s", "cache"})
"""Dataclass fields and mapping keys left out of the hashes: timings and lazy caches."""
TIMING_COLUMNS = frozenset({"wall_time_s"})
"""Columns of the tournament's CSV files that are wall times (baselines' tournament)."""
VOLATILE_SUMMARY_KEYS = frozenset({"wall_time_s"})
"""Keys of ``summary.json`` that are wall times (gtp_udrive's ``simulate``)."""
EPISODE_SCALE = 4
"""Episodes of every transition variant but the ``gtp`` ones are multiplied by this (coverage
against run time: 1 gives a quarter of the transitions)."""
EVAL_SEEDS = tuple(range(1_000_000_007, 1_000_000_027))
"""The 20 fixed evaluation scenes of the shipped models (models/README.md)."""


# --------------------------------------------------------------------------- canonical bytes


def _canon(x: Any, memo: dict[int, tuple[Any, str]]) -> str:
    """A canonical text of ``x``: numbers by ``repr`` (float64 and Python floats alike,
    other dtypes tagged), arrays by dtype, shape and bytes, mappings by sorted key,
    dataclasses by their fields (a ScenarioConfig by the digest of its fields, once)."""
    if x is None:
        return "None"
    if isinstance(x, bool | np.bool_):
        return "T" if x else "F"
    if isinstance(x, int | np.integer):
        return f"i{int(x)}"
    if isinstance(x, float | np.float64):
        return f"f{float(x)!r}"
    if isinstance(x, np.floating):
        return f"{x.dtype.str}:{x.item()!r}"
    if isinstance(x, str):
        return repr(x)
    if isinstance(x, bytes):
        return "b" + x.hex()
    if isinstance(x, np.ndarray):
        if x.dtype == object:
            return "O[" + ",".join(_canon(v, memo) for v in x.ravel()) + f"]{x.shape}"
        return f"a{x.dtype.str}{x.shape}:{np.ascontiguousarray(x).tobytes().hex()}"
    if isinstance(x, Mapping):
        items = sorted(((str(k), v) for k, v in x.items() if str(k) not in SKIPPED_FIELDS))
        return "{" + ",".join(f"{k}:{_canon(v, memo)}" for k, v in items) + "}"
    if isinstance(x, list | tuple):
        return "[" + ",".join(_canon(v, memo) for v in x) + "]"
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        if isinstance(x, gtp_env.ScenarioConfig):
            hit = memo.get(id(x))
            if hit is None:  # the object is kept alive in the memo: its id is not reused
                hit = memo[id(x)] = (x, _sha(_fields(x, {})))
            return "cfg:" + hit[1]
        return _fields(x, memo)
    text = repr(x)
    return f"<{type(x).__name__}>" if " at 0x" in text else text


def _fields(x: Any, memo: dict[int, tuple[Any, str]]) -> str:
    parts = [f"{f.name}={_canon(getattr(x, f.name), memo)}" for f in dataclasses.fields(x)
             if f.name not in SKIPPED_FIELDS]  # fmt: skip
    return f"{type(x).__name__}(" + ",".join(parts) + ")"


def _sha(text: str | bytes) -> str:
    return hashlib.sha256(text.encode() if isinstance(text, str) else text).hexdigest()


def _digest(x: Any) -> str:
    return _sha(_canon(x, {}))


class Hasher:
    """SHA-256 of a stream of tagged values, and the number of transitions fed."""

    def __init__(self) -> None:
        self._h = hashlib.sha256()
        self._memo: dict[int, tuple[Any, str]] = {}
        self.transitions = 0

    def feed(self, tag: str, value: Any) -> None:
        self._h.update(f"{tag}={_canon(value, self._memo)}\n".encode())

    def hexdigest(self) -> str:
        return self._h.hexdigest()


# --------------------------------------------------------------------------- transitions


def _seed_of(name: str) -> int:
    """A seed fixed by the variant's name (adding a variant changes no other's seeds)."""
    return int(_sha(name)[:7], 16)


def _sampler(space: Any, kind: str, rng: np.random.Generator) -> Callable[[], Any]:
    """Seeded random actions: the space's own sampler, or (``"clip"``) continuous actions
    drawn from [-1.5, 1.5] (the env clips them and warns)."""
    if kind == "clip" and not hasattr(space, "n"):
        return lambda: rng.uniform(-1.5, 1.5, 6).astype(np.float32)
    return space.sample


def run_parallel(h: Hasher, name: str, kwargs: dict, episodes: int, opts: dict) -> None:
    """Seeded episodes of ``gtp_env.parallel_env(**kwargs)`` with seeded random actions.

    ``opts``: ``sampler`` (``"space"`` or ``"clip"``), ``reset`` (``"seed"`` every
    episode, ``"once"`` (the first only), ``"scene"`` (from ``initial_scene``) or
    ``"midscene"`` (a reset from the scene half way through the episode)), ``prepared``
    (one-shot: ``pack_prepared`` on one env, ``start_prepared`` on its twin), ``render``
    (hash every ``rgb_array`` frame).
    """
    seed = _seed_of(name)
    env = gtp_env.parallel_env(**kwargs)
    twin = gtp_env.parallel_env(**kwargs) if opts.get("prepared") else None
    rng = np.random.default_rng(seed)
    sample = {}
    for n, a in enumerate(env.possible_agents):
        space = env.action_space(a)
        space.seed(seed + 1 + n)
        sample[a] = _sampler(space, opts.get("sampler", "space"), rng)
    h.feed("spaces", [repr(env.action_space(a)) for a in env.possible_agents])
    h.feed("lattices", [env.lattice(a) for a in env.possible_agents])
    h.feed("bounds", [env.strategy_bounds(a) for a in env.possible_agents])
    reset = opts.get("reset", "seed")
    cfg = gtp_env.load_scenario(kwargs.get("scenario", "default"))
    for ep in range(episodes):
        if reset == "scene":
            out = env.reset(options={"scene": gtp_env.initial_scene(cfg, seed + ep)})
        else:
            out = env.reset(seed=seed + ep if reset != "once" or ep == 0 else None)
        h.feed("reset", out)
        if twin is not None:
            obs, _ = out
            record = env.pack_prepared(sample["opponent"](), obs["ego"])
            h.feed("record", record)
            h.feed("start", twin.start_prepared(record))
            action = {"ego": sample["ego"]()}
            h.feed("action", action)
            h.feed("step", twin.step(action))
            h.transitions += 1
            continue
        if opts.get("render"):
            h.feed("frame", _sha(env.render().tobytes()))
        k = 0
        while env.agents:
            if reset == "midscene" and k == 8:
                scene = env.scene
                h.feed("midscene", scene)
                h.feed("reset", env.reset(options={"scene": scene}))
            actions = {a: sample[a]() for a in env.agents}
            h.feed("action", actions)
            h.feed("step", env.step(actions))
            h.transitions += 1
            k += 1
            if opts.get("render"):
                h.feed("frame", _sha(env.render().tobytes()))
        h.feed("trajectories", env.trajectories())
    env.close()


def run_aec(h: Hasher, name: str, kwargs: dict, episodes: int, opts: dict) -> None:
    """Seeded episodes of ``gtp_env.env(**kwargs)`` (``opts["raw"]``: ``raw_env``): every
    ``last()`` and action of the agent iteration."""
    seed = _seed_of(name)
    env = (gtp_env.raw_env if opts.get("raw") else gtp_env.env)(**kwargs)
    for n, a in enumerate(env.possible_agents):
        env.action_space(a).seed(seed + 1 + n)
    for ep in range(episodes):
        env.reset(seed=seed + ep)
        for agent in env.agent_iter():
            obs, reward, term, trunc, info = env.last()
            h.feed("last", (agent, obs, reward, term, trunc, info))
            action = None if term or trunc else env.action_space(agent).sample()
            h.feed("action", action)
            env.step(action)
            h.transitions += 1
        h.feed("rewards", (env.rewards, env.terminations, env.truncations))
    env.close()


def run_gym(h: Hasher, name: str, kwargs: dict, episodes: int, opts: dict) -> None:
    """Seeded episodes of ``gymnasium.make(**kwargs)`` (``opts["reset"]``: ``"seed"`` every
    episode or ``"once"``; ``opts["prepared"]``: ``prepare_episode`` / ``start_prepared``
    on a twin)."""
    seed = _seed_of(name)
    kwargs = dict(kwargs)
    env_id = kwargs.pop("id")
    opponent = kwargs.pop("opponent", "nominal")
    make_opponent = opponent if callable(opponent) else lambda: opponent
    env = gymnasium.make(env_id, opponent=make_opponent(), **kwargs)
    twin = gymnasium.make(env_id, opponent=make_opponent(), **kwargs)
    env.action_space.seed(seed + 1)
    h.feed("spaces", (repr(env.action_space), repr(env.observation_space)))
    for ep in range(episodes):
        ep_seed = seed + ep if opts.get("reset", "seed") == "seed" or ep == 0 else None
        if opts.get("prepared"):
            record = env.unwrapped.prepare_episode(seed=ep_seed)
            h.feed("record", record)
            h.feed("start", twin.unwrapped.start_prepared(record))
            action = env.action_space.sample()
            h.feed("action", action)
            h.feed("step", twin.unwrapped.step(action))
            h.transitions += 1
            continue
        h.feed("reset", env.reset(seed=ep_seed))
        done = False
        while not done:
            action = env.action_space.sample()
            h.feed("action", action)
            out = env.step(action)
            h.feed("step", out)
            h.transitions += 1
            done = out[2] or out[3]
    env.close()
    twin.close()


def transition_variants() -> list[tuple[str, Callable, dict, int, dict]]:
    """Every variant: ``(name, runner, kwargs, episodes, options)``."""
    out: list[tuple[str, Callable, dict, int, dict]] = []
    action_types = {
        "continuous": "continuous",
        "discrete": "discrete",
        "ego_discrete": {"ego": "discrete", "opponent": "continuous"},
        "opponent_discrete": {"ego": "continuous", "opponent": "discrete"},
    }

    def par(name: str, episodes: int, opts: dict | None = None, **kwargs: Any) -> None:
        out.append((f"parallel/{name}", run_parallel, kwargs, episodes * EPISODE_SCALE, opts or {}))

    for label, types in action_types.items():
        par(f"one_shot/{label}", 40, mode="one_shot", action_type=types)
        for reward, step_payoff in (("terminal", None), ("terminal", True), ("dense", None)):
            extra = "+step_payoff" if step_payoff else ""
            par(f"receding/{label}/{reward}{extra}", 12, mode="receding", action_type=types,
                reward=reward, step_payoff=step_payoff)  # fmt: skip
    par("one_shot/continuous/dense", 20, mode="one_shot", reward="dense")
    par("one_shot/continuous/step_payoff", 20, mode="one_shot", step_payoff=True)
    for scenario in gtp_env.available_scenarios():
        if scenario == "default":
            continue
        par(f"one_shot/scenario={scenario}", 20, mode="one_shot", scenario=scenario)
        par(f"receding/scenario={scenario}", 6, mode="receding", scenario=scenario)
        par(f"receding/scenario={scenario}/dense", 6, mode="receding", scenario=scenario,
            reward="dense")  # fmt: skip
    routes = {
        "opponent_right_west": {"opponent.route": "right", "opponent.approach": "west"},
        "opponent_left_north": {"opponent.route": "left"},
        "ego_straight_east": {"ego.route": "straight", "ego.approach": "east"},
    }
    for label, override in routes.items():
        par(f"one_shot/{label}", 20, mode="one_shot", **override)
        par(f"receding/{label}/dense", 6, mode="receding", reward="dense", **override)
    par("one_shot/dt=0.1", 20, mode="one_shot", time={"dt": 0.1})
    par("receding/dt=0.1/dense", 6, mode="receding", reward="dense", time={"dt": 0.1})
    par("receding/decision_interval=1.0", 6, mode="receding", time={"decision_interval": 1.0})
    par("receding/max_cycles=6", 8, mode="receding", max_cycles=6)
    par("receding/max_cycles=6/dense", 8, mode="receding", max_cycles=6, reward="dense")
    lattice = {"ego": {"waypoints": "nominal", "v_c": [3.0, 8.0, 12.0], "tau": [0.0, 3.0]},
               "opponent": {"v_c": [5.0, 11.0]}}  # fmt: skip
    par("one_shot/discrete/custom_lattice", 30, mode="one_shot", action_type="discrete",
        lattice=lattice)  # fmt: skip
    par("receding/discrete/custom_lattice", 8, mode="receding", action_type="discrete",
        lattice=lattice)  # fmt: skip
    par("one_shot/continuous/clipped", 20, {"sampler": "clip"}, mode="one_shot")
    par("receding/continuous/clipped/dense", 8, {"sampler": "clip"}, mode="receding",
        reward="dense")  # fmt: skip
    par("one_shot/reset_once", 20, {"reset": "once"}, mode="one_shot")
    par("receding/reset_once", 8, {"reset": "once"}, mode="receding")
    par("one_shot/reset_scene", 20, {"reset": "scene"}, mode="one_shot")
    par("receding/reset_scene/dense", 6, {"reset": "scene"}, mode="receding", reward="dense")
    par("receding/reset_midscene", 8, {"reset": "midscene"}, mode="receding")
    par("receding/reset_midscene/dense", 8, {"reset": "midscene"}, mode="receding",
        reward="dense")  # fmt: skip
    for label, types in action_types.items():
        par(f"one_shot/{label}/prepared", 20, {"prepared": True}, mode="one_shot",
            action_type=types)  # fmt: skip
    par("one_shot/continuous/clipped/prepared", 20, {"prepared": True, "sampler": "clip"},
        mode="one_shot")  # fmt: skip
    par("receding/rgb_array", 1, {"render": True}, mode="receding", render_mode="rgb_array",
        render_size=(160, 120))  # fmt: skip
    par("one_shot/rgb_array", 2, {"render": True}, mode="one_shot", render_mode="rgb_array",
        render_size=(160, 120))  # fmt: skip

    def aec(name: str, episodes: int, opts: dict | None = None, **kwargs: Any) -> None:
        out.append((f"aec/{name}", run_aec, kwargs, episodes * EPISODE_SCALE, opts or {}))

    for label in ("continuous", "discrete", "ego_discrete"):
        aec(f"one_shot/{label}", 20, mode="one_shot", action_type=action_types[label])
        aec(f"receding/{label}", 6, mode="receding", action_type=action_types[label])
    aec("receding/continuous/dense", 6, mode="receding", reward="dense")
    aec("raw/receding/continuous", 4, {"raw": True}, mode="receding")
    aec("raw/one_shot/discrete", 10, {"raw": True}, mode="one_shot", action_type="discrete")

    def gym(name: str, episodes: int, opts: dict | None = None, **kwargs: Any) -> None:
        scale = 1 if kwargs.get("opponent") == "gtp" else EPISODE_SCALE  # gtp solves: slow
        out.append((f"gym/{name}", run_gym, kwargs, episodes * scale, opts or {}))

    cheap = ("nominal", "random", "gap_acceptance", "cautious", "aggressive")
    for env_id, spec in gtp_env.ENV_IDS.items():
        short = env_id.split("/")[1]
        one_shot = spec["mode"] == "one_shot"
        for opponent in cheap:
            gym(f"{short}/{opponent}", 30 if one_shot else 8, id=env_id, opponent=opponent)
        gym(f"{short}/NominalAgent", 10 if one_shot else 3, id=env_id,
            opponent=agents.NominalAgent)  # fmt: skip
        gym(f"{short}/random/reset_once", 20 if one_shot else 6, {"reset": "once"}, id=env_id,
            opponent="random")  # fmt: skip
        k = gtp_env.parallel_env(mode=spec["mode"], action_type="discrete").action_space("ego").n
        gym(f"{short}/discrete_random_opponent", 20 if one_shot else 6, id=env_id,
            opponent=lambda k=k: agents.RandomAgent(n_actions=k),
            opponent_action_type="discrete")  # fmt: skip
        if one_shot:
            for opponent in ("nominal", "random"):
                gym(f"{short}/{opponent}/prepared", 20, {"prepared": True}, id=env_id,
                    opponent=opponent)  # fmt: skip
            gym(f"{short}/gtp", 8, id=env_id, opponent="gtp")
        else:
            for opponent in ("nominal", "random", "aggressive"):
                gym(f"{short}/{opponent}/dense", 6, id=env_id, opponent=opponent,
                    reward="dense")  # fmt: skip
            gym(f"{short}/nominal/step_payoff", 4, id=env_id, step_payoff=True)
    gym("UnprotectedLeftTurn-v0/gtp", 3, id="gtp_env/UnprotectedLeftTurn-v0", opponent="gtp")
    gym("UnprotectedLeftTurnOneShot-v0/scenario=case2/gtp", 4,
        id="gtp_env/UnprotectedLeftTurnOneShot-v0", scenario="case2", opponent="gtp")  # fmt: skip
    return out


def section_transitions() -> dict[str, Any]:
    variants: dict[str, dict[str, Any]] = {}
    combined = hashlib.sha256()
    total = 0
    for name, runner, kwargs, episodes, opts in transition_variants():
        h = Hasher()
        t0 = time.perf_counter()
        runner(h, name, kwargs, episodes, opts)
        dt = time.perf_counter() - t0
        variants[name] = {"episodes": episodes, "transitions": h.transitions,
                          "sha256": h.hexdigest()}  # fmt: skip
        combined.update(f"{name}={h.hexdigest()}\n".encode())
        total += h.transitions
        print(f"  {name:58s}{h.transitions:6d} transitions {dt:6.2f} s  {h.hexdigest()[:16]}")
    return {"variants": variants, "count": len(variants), "transitions": total,
            "sha256": combined.hexdigest()}  # fmt: skip


# --------------------------------------------------------------------------- model API


def _equilibrium(eq: Any) -> dict[str, Any]:
    """A solve's answer without its wall time (and without budget diagnostics' timings)."""
    return {f.name: getattr(eq, f.name) for f in dataclasses.fields(eq)
            if f.name not in SKIPPED_FIELDS}  # fmt: skip


def section_api() -> dict[str, Any]:
    out: dict[str, Any] = {}
    for name in gtp_env.available_scenarios():
        cfg = gtp_env.load_scenario(name)
        env = gtp_env.parallel_env(cfg, mode="one_shot")
        lat = {a: env.lattice(a) for a in ("ego", "opponent")}
        for seed in (0, 1) if name == "default" else (0,):
            key = f"{name}/seed={seed}"
            scene = gtp_env.initial_scene(cfg, seed)
            pay, ego_t, opp_t = gtp_env.evaluate(scene, scene.nominal("ego"),
                                                 scene.nominal("opponent"))  # fmt: skip
            nominal = {"scene": _digest(scene), "payoffs": _digest(pay),
                       "terms": {a: dict(pay.terms(a)) for a in ("ego", "opponent")},
                       "trajectories": _digest((ego_t, opp_t))}  # fmt: skip
            pay, ego_t, opp_t = gtp_env.evaluate(scene, lat["ego"], lat["opponent"])
            again = {k: _digest(gtp_env.payoff_matrix(ego_t, opp_t, cfg, kernel=k))
                     for k in ("compiled", "numpy")}  # fmt: skip
            q_sum = {a: float(pay.player(a).Q.sum()) for a in ("ego", "opponent")}
            lattice = {"payoffs": _digest(pay), "trajectories": _digest((ego_t, opp_t)),
                       "payoff_matrix": again, "Q_sum": q_sum}  # fmt: skip
            eq = agents.solve(scene)
            eq_lat = agents.solve(scene, lattice=lat)
            cert = agents.equilibrium_gap(scene, eq.ego, eq.opponent, budget=128)
            solves = {
                "fast": _digest(_equilibrium(eq)), "fast_J": eq.J, "fast_Q": eq.Q,
                "fast_label": eq.label, "lattice": _digest(_equilibrium(eq_lat)),
                "lattice_J": eq_lat.J, "lattice_Q": eq_lat.Q,
                "certificate": _digest(cert), "certificate_J": cert.J,
            }  # fmt: skip
            out[key] = {"nominal": nominal, "lattice": lattice, "solve": solves}
            print(f"  {key:20s} fast J {eq.J:.3e}  lattice J {eq_lat.J:.3e}  certificate J "
                  f"{cert.J:.3e}")  # fmt: skip
    # a small reference (PSO) solve, and the agent's action in both modes
    scene = gtp_env.initial_scene(gtp_env.load_scenario("case2"), 0)
    ref = agents.solve(scene, mode="reference", seed=3, swarm=6, iters=3, inner_swarm=6,
                       inner_iters=3)  # fmt: skip
    out["case2/reference_small"] = {"sha256": _digest(_equilibrium(ref)), "J": ref.J, "Q": ref.Q}
    for mode in ("one_shot", "receding"):
        env = gtp_env.parallel_env("case2", mode=mode)
        obs, infos = env.reset(seed=5)
        acts = {}
        for a in ("ego", "opponent"):
            agent = agents.GTPAgent()
            agent.reset(seed=5)
            acts[a] = agent.act(obs[a], infos[a])
        out[f"GTPAgent/{mode}"] = {"sha256": _digest(acts),
                                   "actions": {a: v.tolist() for a, v in acts.items()}}  # fmt: skip
    out["sha256"] = _digest(out)
    return out


# --------------------------------------------------------------------------- command line


def _cli(args: list[str]) -> str:
    """stdout of ``python -m gtp_udrive ARGS``, importing this very code (exit 0 required)."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(PACKAGE_ROOT), *filter(None, [env.get("PYTHONPATH")])])
    env.pop("GTP_UDRIVE_MODELS", None)  # the models of this checkout
    proc = subprocess.run([sys.executable, "-m", "gtp_udrive", *args], cwd=ROOT, env=env,
                          capture_output=True, text=True)  # fmt: skip
    if proc.returncode:
        sys.stderr.write(proc.stderr)
        raise RuntimeError(f"gtp_udrive {' '.join(args)} exited with {proc.returncode}")
    return proc.stdout


def _summary(path: Path) -> dict[str, Any]:
    summary = json.loads(path.read_text())
    return {k: v for k, v in summary.items() if k not in VOLATILE_SUMMARY_KEYS}


def section_demo() -> dict[str, Any]:
    with tempfile.TemporaryDirectory(prefix="fingerprint_demo_") as tmp:
        out = Path(tmp).resolve()
        text = _cli(["demo", "--out", str(out), "--certify-budget", "0"])
        text = text.replace(str(out), "<out>")
        summaries = {name: _summary(out / name / "summary.json")
                     for name in sorted(p.name for p in out.iterdir() if p.is_dir())}  # fmt: skip
    res = {"stdout": text.splitlines(), "stdout_sha256": _sha(text),
           "summaries": summaries,
           "summary_sha256": {k: _digest(v) for k, v in summaries.items()}}  # fmt: skip
    res["sha256"] = _digest(res)
    return res


SIMULATE_RUNS = {
    "case2/receding/gtp_vs_gtp": ["--scenario", "case2", "--mode", "receding",
                                  "--certify-budget", "0"],
    "default/seed=3/ppo_vs_gap_acceptance/J": ["--scenario", "default", "--seed", "3", "--ego",
                                               "ppo", "--opponent", "gap_acceptance",
                                               "--certify-budget", "64"],
    "default/seed=1/dqn_vs_cautious": ["--scenario", "default", "--seed", "1", "--ego", "dqn",
                                       "--opponent", "cautious", "--certify-budget", "0"],
    "default/seed=2/receding/ppo_vs_random": ["--scenario", "default", "--seed", "2", "--mode",
                                              "receding", "--ego", "ppo", "--opponent",
                                              "random", "--certify-budget", "0"],
}  # fmt: skip
"""``gtp-udrive simulate`` runs beyond the demo's (name -> arguments but ``--out``)."""


def section_simulate() -> dict[str, Any]:
    res: dict[str, Any] = {}
    for name, args in SIMULATE_RUNS.items():
        with tempfile.TemporaryDirectory(prefix="fingerprint_simulate_") as tmp:
            out = Path(tmp).resolve() / "run"
            text = _cli(["simulate", *args, "--out", str(out)]).replace(str(out), "<out>")
            summary = _summary(out / "summary.json")
        res[name] = {"stdout": text.splitlines(), "summary": summary,
                     "summary_sha256": _digest(summary)}  # fmt: skip
        print(f"  {name}: {res[name]['summary_sha256'][:16]}")
    res["sha256"] = _digest(res)
    return res


def _csv_without(text: str, drop: frozenset[str]) -> str:
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return ""
    keep = [i for i, col in enumerate(rows[0]) if col not in drop]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    for r in rows:
        w.writerow([r[i] for i in keep])
    return buf.getvalue()


TOURNAMENTS = {
    "one_shot": ["--ego", "gtp,nominal,ppo", "--opponent", "nominal,gtp", "--episodes", "4",
                 "--seeds", "2"],
    "one_shot_models": ["--ego", "dqn,sac,ppo_gtp,sac_gtp,ppo_selfplay,random", "--opponent",
                        "sac_selfplay,aggressive", "--episodes", "3", "--seeds", "2",
                        "--br-budget", "64", "--base-seed", "3"],
    "receding": ["--mode", "receding", "--ego",
                 "nominal,gap_acceptance,cautious,aggressive,random,ppo,sac,ppo_gtp,sac_gtp",
                 "--opponent", "nominal,random,ppo_selfplay", "--episodes", "3", "--seeds", "2",
                 "--base-seed", "7"],
}  # fmt: skip
"""``gtp-udrive evaluate`` runs (name -> arguments but ``--out``, ``--workers``, progress)."""


def section_tournament() -> dict[str, Any]:
    res: dict[str, Any] = {}
    for name, args in TOURNAMENTS.items():
        with tempfile.TemporaryDirectory(prefix="fingerprint_tournament_") as tmp:
            out = Path(tmp).resolve()
            _cli(["evaluate", *args, "--out", str(out), "--workers", "1", "--no-progress"])
            results = _csv_without((out / "results.csv").read_text(), TIMING_COLUMNS)
            episodes = _csv_without((out / "episodes.csv").read_text(), TIMING_COLUMNS)
            table = (out / "results.md").read_text()
        res[name] = {"results_csv": results.splitlines(), "results_md": table.splitlines(),
                     "episodes_csv_sha256": _sha(episodes),
                     "episodes": len(episodes.splitlines()) - 1,
                     "results_csv_sha256": _sha(results)}  # fmt: skip
        print(f"  {name}: results {_sha(results)[:16]}, {res[name]['episodes']} episodes "
              f"{_sha(episodes)[:16]}")  # fmt: skip
    res["sha256"] = _digest(res)
    return res


# --------------------------------------------------------------------------- shipped models


def _model_setup(stem: str) -> tuple[str, str, int]:
    """``(mode, opponent, scenes)`` of a shipped model's name (models/README.md)."""
    m = re.fullmatch(r"[a-z0-9]+_(oneshot|receding)_(vs_[a-z_]+|selfplay)", stem)
    if m is None:
        return "one_shot", "nominal", len(EVAL_SEEDS)
    mode = "one_shot" if m.group(1) == "oneshot" else "receding"
    opponent = m.group(2).removeprefix("vs_")
    # the gtp opponent re-solves every 0.5 s in receding mode: a few scenes only
    scenes = 5 if (opponent == "gtp" and mode == "receding") else len(EVAL_SEEDS)
    return mode, opponent, scenes


def section_models() -> dict[str, Any]:
    import torch

    torch.set_num_threads(1)
    res: dict[str, Any] = {}
    for path in sorted((ROOT / "models").glob("*.zip")):
        stem = path.stem
        mode, opponent_name, scenes = _model_setup(stem)
        ego = agents.SB3Agent(path)
        if opponent_name == "selfplay":
            opponent: Any = agents.SB3Agent(path)
        elif opponent_name == "gtp":
            # to convergence (deterministic); the receding models trained against budget_ms=20
            opponent = agents.GTPAgent()
        else:
            opponent = opponent_name
        env_id = next(i for i, s in gtp_env.ENV_IDS.items()
                      if s == {"mode": mode, "action_type": ego.action_type})  # fmt: skip
        env = gymnasium.make(env_id, opponent=opponent)
        returns, opp_returns, outcomes = [], [], []
        for seed in EVAL_SEEDS[:scenes]:
            obs, info = env.reset(seed=seed)
            ego.reset(seed=seed)
            total, done = 0.0, False
            while not done:
                obs, reward, term, trunc, info = env.step(ego.act(obs, info))
                total += reward
                done = term or trunc
            returns.append(total)
            opp_returns.append(info["opponent_reward"])
            outcomes.append(info.get("outcome"))
        env.close()
        mean = float(np.mean(returns))
        res[stem] = {"env_id": env_id, "opponent": opponent_name,
                     "seeds": list(EVAL_SEEDS[:scenes]), "returns": returns,
                     "opponent_final_rewards": opp_returns, "outcomes": outcomes,
                     "mean_return": mean, "mean_Q_ego": -mean,
                     "mean_opponent_final_reward": float(np.mean(opp_returns))}  # fmt: skip
        print(f"  {stem:26s} vs {opponent_name:9s} {scenes:2d} scenes: mean return {mean!r}")
    res["sha256"] = _digest(res)
    return res


# --------------------------------------------------------------------------- main


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


SECTIONS: dict[str, Callable[[], dict[str, Any]]] = {
    "transitions": section_transitions,
    "api": section_api,
    "demo": section_demo,
    "simulate": section_simulate,
    "tournament": section_tournament,
    "models": section_models,
}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=None, help="write the fingerprint here as JSON (atomically)")
    p.add_argument("--quick", action="store_true", help="the transitions section only")
    args = p.parse_args(argv)

    cpu = cpu_model()
    print(f"cpu: {cpu} ({os.cpu_count()} cores)")
    print(f"code: {PACKAGE_ROOT}")
    dists = ("numpy", "numba", "gymnasium", "pettingzoo", "stable-baselines3", "torch", "pygame")
    environment = {"cpu": cpu, "python": platform.python_version(),
                   **{d: package_version(d) for d in dists}}  # fmt: skip
    result: dict[str, Any] = {"fingerprint_version": 1, "quick": args.quick,
                              "environment": environment}  # fmt: skip
    names = ["transitions"] if args.quick else list(SECTIONS)
    t_all = time.perf_counter()
    for name in names:
        print(f"[{name}]")
        t0 = time.perf_counter()
        result[name] = SECTIONS[name]()
        print(f"[{name}] {result[name]['sha256']} ({time.perf_counter() - t0:.1f} s)")
    result["sha256"] = _sha("".join(f"{n}={result[n]['sha256']}\n" for n in names))
    print(f"transitions: {result['transitions']['transitions']} over "
          f"{result['transitions']['count']} variants")  # fmt: skip
    print(f"fingerprint: {result['sha256']} ({time.perf_counter() - t_all:.1f} s)")
    if args.out:
        _write_atomic(Path(args.out), json.dumps(result, indent=1, sort_keys=True) + "\n")
        print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
