"""Convergence: certified J against wall time, the paper's nested PSO against fast mode.

On ``case1``, ``case2`` and --scenes seeded scenes of ``default`` (from --first-scene; the
default 100-109 are held out: the reference mode's settings were chosen on scenes 0-2),
in one run, one process:

- ``reference`` (``SolverConfig(mode="reference")``, the paper's nested PSO, its default
  settings): one solve per scene; its global best after each outer iteration
  (``info["trace"]``) is certified by :func:`agents.equilibrium_gap` at up to
  --checkpoints instants (log-spaced in time, the last one always);
- ``fast`` (default mode): the full solve, and anytime solves cut at --fast-budgets ms,
  each certified.

The time to certified J <= --target is, for the reference, the first certified checkpoint
at or under it (so at most the checkpoints' resolution late), for fast the full solve's
time if it is certified. Beside the figures: one batched 256 x 256 payoff timed in the same
run (the machine's yardstick), and the CPU model. Writes the raw results (JSON) and the
figure (PNG), atomically.

Pin to one core: ``taskset -c 1 python benchmarks/convergence.py``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from tqdm import tqdm

from agents import equilibrium_gap, solve
from gtp_env.config import load_scenario
from gtp_env.io import atomic_path
from gtp_env.model.payoff import payoff_matrix
from gtp_env.model.scene import initial_scene, rollout_agent
from gtp_env.model.strategy import action_to_strategy, agent_bounds

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import cpu_model  # noqa: E402, F401 (a sibling script; bench_play and bench_solver import it from here)

FLOOR = 1e-6
"""Certified J drawn at this value when it is 0 (log axis) [-]."""


def payoff_yardstick(repeats: int = 5, n: int = 256, clock=time.perf_counter) -> float:
    """Median time [s] of one batched n x n payoff (``benchmarks/bench_payoff.py``'s), by
    ``clock``: wall time by default; ``time.thread_time`` gives the CPU time, which waits
    for a shared core do not inflate."""
    rng = np.random.default_rng(0)
    cfg = load_scenario("default", ego={"distance": 30.0, "speed": 9.0},
                        opponent={"distance": 45.0, "speed": 11.0})  # fmt: skip
    scene = initial_scene(cfg, rng)
    se = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "ego"))
    so = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "opponent"))
    ego, opp = rollout_agent(scene, "ego", se), rollout_agent(scene, "opponent", so)
    payoff_matrix(ego.take([0, 1]), opp.take([0, 1]), cfg)
    times = []
    for _ in range(repeats):
        t0 = clock()
        payoff_matrix(ego, opp, cfg)
        times.append(clock() - t0)
    return statistics.median(times)


def checkpoints(trace: list[dict], count: int) -> list[int]:
    """Indices of up to ``count`` trace entries, log-spaced in time, the last included."""
    if len(trace) <= count:
        return list(range(len(trace)))
    t = np.array([e["t"] for e in trace])
    want = np.geomspace(max(t[0], 1e-3), t[-1], count)
    picks = {int(np.searchsorted(t, w, side="left").clip(0, len(t) - 1)) for w in want}
    return sorted(picks | {len(trace) - 1})


def _setting(text: str) -> tuple[str, object]:
    """``KEY=VALUE`` of --reference-set; VALUE read as JSON (a number, null), else text."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise SystemExit(f"--reference-set takes KEY=VALUE, got {text!r}")
    try:
        return key, json.loads(value)
    except json.JSONDecodeError:
        return key, value


def run_scene(name: str, seed: int, args: argparse.Namespace) -> dict:
    """Both modes on one scene: each answer's certified J against its wall time."""
    scene = initial_scene(load_scenario(name), seed)

    def cert(se, so) -> float:
        return equilibrium_gap(scene, np.asarray(se), np.asarray(so), budget=args.budget).J

    row: dict = {"scene": f"{name}:{seed}", "reference": [], "fast": []}
    ref = solve(scene, mode="reference", seed=0, **args.reference_set)
    row["reference_wall_s"] = ref.wall_time
    row["reference_evaluations"] = ref.evaluations
    row["reference_iterations"] = ref.iterations
    row["reference_own_J"] = ref.J
    trace = ref.info["trace"]
    for k in checkpoints(trace, args.checkpoints):
        e = trace[k]
        row["reference"].append({"t": e["t"], "own_J": e["J"], "J": cert(e["ego"], e["opponent"])})
    for budget in [*args.fast_budgets, None]:
        fast = solve(scene, budget_ms=budget)
        row["fast"].append(
            {"t": fast.wall_time, "budget_ms": budget, "own_J": fast.J,
             "J": cert(fast.ego, fast.opponent)}
        )  # fmt: skip
    row["fast"].sort(key=lambda p: p["t"])
    hit = [p["t"] for p in row["reference"] if p["J"] <= args.target]
    row["reference_time_to_target"] = min(hit) if hit else None
    row["reference_final_J"] = row["reference"][-1]["J"]
    full = [p for p in row["fast"] if p["budget_ms"] is None][0]
    row["fast_final_J"], row["fast_wall_s"] = full["J"], full["t"]
    row["fast_time_to_target"] = full["t"] if full["J"] <= args.target else None
    return row


def plot(rows: list[dict], path: str, title: str, target: float) -> None:
    """Certified J against wall time, one thin line per scene and mode."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from gtp_env.render.plots import save_figure

    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    for mode, color in (("reference", "tab:red"), ("fast", "tab:blue")):
        for n, row in enumerate(rows):
            pts = row[mode]
            t = [p["t"] for p in pts]
            J = [max(p["J"], FLOOR) for p in pts]
            label = None if n else {"reference": "reference (nested PSO)", "fast": "fast"}[mode]
            ax.plot(t, J, "-o", color=color, alpha=0.55, lw=1.0, ms=3, label=label)
    ax.axhline(target, color="k", ls="--", lw=0.8, label=f"certified J = {target:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the solve [s]")
    ax.set_ylabel(f"certified J (eq. 5) [-], 0 drawn at {FLOOR:g}")
    ax.set_title(title, fontsize=9)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save_figure(fig, path, dpi=130)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=10, help="seeded scenes of 'default'")
    parser.add_argument("--first-scene", type=int, default=100,
                        help="seed of the first default scene (100: held out)")  # fmt: skip
    parser.add_argument("--no-paper-cases", action="store_true",
                        help="leave out case1 and case2")  # fmt: skip
    parser.add_argument("--budget", type=int, default=2048, help="certificate samples per player")
    parser.add_argument("--checkpoints", type=int, default=8,
                        help="reference checkpoints certified per scene")  # fmt: skip
    parser.add_argument("--fast-budgets", type=float, nargs="*", default=[5.0, 10.0, 20.0],
                        help="anytime budgets of extra fast solves [ms]")  # fmt: skip
    parser.add_argument("--target", type=float, default=1e-3, help="certified J to reach")
    parser.add_argument("--reference-set", nargs="*", default=[], metavar="KEY=VALUE",
                        help="SolverConfig fields of the reference solves (default: its "
                             "defaults), e.g. swarm=8 inner_iters=20")  # fmt: skip
    parser.add_argument("--out", default="out/convergence.json", help="raw results (JSON)")
    parser.add_argument("--figure", default="docs/convergence.png", help="the figure (PNG)")
    args = parser.parse_args()
    args.reference_set = dict(_setting(text) for text in args.reference_set)

    scenes = [] if args.no_paper_cases else [("case1", 0), ("case2", 0)]
    scenes += [("default", s) for s in range(args.first_scene, args.first_scene + args.scenes)]
    solve(initial_scene(load_scenario("default"), 0))  # compile the kernels outside the timings
    yard_before = payoff_yardstick()
    rows = []
    for name, seed in tqdm(scenes, desc="scenes"):
        rows.append(run_scene(name, seed, args))
        r = rows[-1]
        tqdm.write(
            f"{r['scene']:12s} reference {r['reference_wall_s']:6.1f} s certified J "
            f"{r['reference_final_J']:.2e} (to {args.target:g}: {r['reference_time_to_target']})"
            f" | fast {1e3 * r['fast_wall_s']:6.1f} ms certified J {r['fast_final_J']:.2e}"
        )
    yard = statistics.median([yard_before, payoff_yardstick()])

    cpu = cpu_model()
    print(f"machine: {cpu}, {os.cpu_count()} cores, affinity {len(os.sched_getaffinity(0))} "
          f"core(s); yardstick: one batched 256 x 256 payoff {1e3 * yard:.1f} ms (median, "
          f"before and after)")  # fmt: skip
    print(f"{'scene':12s}{'ref s':>8s}{'ref J':>10s}{'ref->tgt s':>11s}{'fast ms':>9s}"
          f"{'fast J':>10s}{'ratio':>8s}")  # fmt: skip
    ratios = []
    for r in rows:
        tr, tf = r["reference_time_to_target"], r["fast_time_to_target"]
        ratio = tr / tf if tr is not None and tf is not None else math.nan
        if math.isfinite(ratio):
            ratios.append(ratio)
        print(f"{r['scene']:12s}{r['reference_wall_s']:8.1f}{r['reference_final_J']:10.2e}"
              f"{tr if tr is not None else math.nan:11.1f}{1e3 * r['fast_wall_s']:9.1f}"
              f"{r['fast_final_J']:10.2e}{ratio:8.0f}")  # fmt: skip
    ok = {m: sum(r[f"{m}_final_J"] <= args.target for r in rows) for m in ("reference", "fast")}
    print(f"certified J <= {args.target:g} at the end: reference {ok['reference']}/{len(rows)}, "
          f"fast {ok['fast']}/{len(rows)}")  # fmt: skip
    ref_t = [r["reference_wall_s"] for r in rows]
    print(f"reference solve: median {statistics.median(ref_t):.1f} s = "
          f"{statistics.median(ref_t) / yard:.0f} yardsticks; fast: median "
          f"{1e3 * statistics.median([r['fast_wall_s'] for r in rows]):.1f} ms")  # fmt: skip
    if ratios:
        print(f"time to certified J <= {args.target:g}, reference / fast, on the {len(ratios)} "
              f"scenes both reach it: median {statistics.median(ratios):.0f}x (range "
              f"{min(ratios):.0f}-{max(ratios):.0f}x)")  # fmt: skip
    meta = {"cpu": cpu, "yardstick_s": yard, "target": args.target, "budget": args.budget,
            "reference_set": args.reference_set}  # fmt: skip
    with atomic_path(args.out) as tmp:
        tmp.write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    title = (f"{len(rows)} scenes ({', '.join(r['scene'] for r in rows[:3])}, ...); {cpu}; "
             f"256x256 payoff {1e3 * yard:.0f} ms")  # fmt: skip
    plot(rows, args.figure, title, args.target)
    print(f"wrote {args.out} and {args.figure}")


if __name__ == "__main__":
    t0 = time.perf_counter()
    main()
    print(f"total {time.perf_counter() - t0:.0f} s")
