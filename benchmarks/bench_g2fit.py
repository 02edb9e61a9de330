"""Benchmark: the compiled G2 fits against pyclothoids, per row, on the same rows.

For each route, on N waypoint rows drawn uniformly from the route's strategy box
(default scenario, rounded to 1e-9 m as ``build_paths`` rounds them):

- ``library``: :func:`gtp_env.model.paths._fit_rows` (one pyclothoids ``G2solve3arc.build``
  per G2 fit and the reads of its arcs; rows given as the lists ``build_paths`` makes);
- ``kernel``: :func:`gtp_env.kernels.g2fit.fit_rows` (output arrays allocated per call);
- ``into``: :func:`gtp_env.kernels.g2fit.fit_rows_into` (output arrays preallocated).

Each figure is the median over --repeats runs (the three calls interleaved), in
microseconds per row, wall time and this process's CPU time (on a shared core the wall time
also counts the waits), with the ratio library / kernel of the same run; N = 200 is one solver poll's worth, N = 2,000 a larger
batch. The kernel's statuses are checked equal to the library's and its raw entries on
solved rows within 1e-9 relative (the largest difference is printed).

Pin to one core: ``taskset -c 1 python benchmarks/bench_g2fit.py``.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from gtp_env.config import ScenarioConfig
from gtp_env.kernels import g2fit
from gtp_env.model import paths as P

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import machine_line  # noqa: E402 (a sibling script)


def _rows(cfg: ScenarioConfig, route: str, n: int, seed: int) -> np.ndarray:
    box = cfg.strategy_boxes[route]
    shift = np.array([0.0, cfg.road.R, 0.0, cfg.road.R])
    wp = np.random.default_rng(seed).uniform(box.low[:4] + shift, box.high[:4] + shift, (n, 4))
    return np.round(wp, 9)


def _interleaved_times(repeats: int, calls) -> list[tuple[float, float]]:
    """Median wall time and median CPU time of this process [s] of each ``(fn, args)`` in
    ``calls``, the calls interleaved (one of each per repeat), so that a shared core's
    changing load falls on all of them alike; the CPU time leaves out the waits."""
    wall: list[list[float]] = [[] for _ in calls]
    cpu: list[list[float]] = [[] for _ in calls]
    for _ in range(repeats):
        for k, (fn, fn_args) in enumerate(calls):
            t0, c0 = time.perf_counter(), time.process_time()
            fn(*fn_args)
            wall[k].append(time.perf_counter() - t0)
            cpu[k].append(time.process_time() - c0)
    return [(statistics.median(w), statistics.median(c)) for w, c in zip(wall, cpu, strict=True)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[200, 2000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    print(machine_line("numpy", "numba", "pyclothoids"))
    cfg = ScenarioConfig()
    lane_width, R = cfg.road.lane_width, cfg.road.R
    x1 = lane_width / 2.0
    print(f"rows: uniform in each route's strategy box (default scenario), seed {args.seed}")
    print("us per row, wall (cpu: this process's CPU time); ratio = library / kernel")
    head = f"{'route':<9} {'N':>5} {'library':>15} {'kernel':>15} {'into':>15} {'ratio':>13}"
    print(head + "  max rel")
    for route in P.ROUTES:
        code = g2fit.ROUTE_CODES[route]
        th1, th2, th3 = P.route_headings(route)
        for n in args.sizes:
            wp = _rows(cfg, route, n, args.seed)
            cols = (wp[:, 2:] if route == "right" else wp).tolist()
            status = np.empty(n, dtype=np.int64)
            raw = np.empty((n, 6 * P._N_ARCS[route]))
            g2fit.fit_rows(code, x1, R, th1, th2, th3, wp[:2])  # load the compiled kernel
            st_l, params = P._fit_rows(route, lane_width, R, cols)
            st_k, raw_k = g2fit.fit_rows(code, x1, R, th1, th2, th3, wp)
            raw_l = np.frombuffer(params, dtype=np.float64).reshape(n, -1)
            if not np.array_equal(np.array(st_l), st_k):
                raise SystemExit(f"{route}: statuses differ from the library's")
            ok = st_k >= 0
            with np.errstate(all="ignore"):
                d = np.abs(raw_l[ok] - raw_k[ok])
                rel = float(np.max(np.where(d == 0.0, 0.0, d / np.abs(raw_l[ok])), initial=0.0))
            if rel > 1e-9:
                raise SystemExit(f"{route}: raw entries differ by {rel:.3g} relative")
            t_lib, t_ker, t_into = _interleaved_times(
                args.repeats,
                [
                    (P._fit_rows, (route, lane_width, R, cols)),
                    (g2fit.fit_rows, (code, x1, R, th1, th2, th3, wp)),
                    (g2fit.fit_rows_into, (code, x1, R, th1, th2, th3, wp, status, raw)),
                ],
            )
            us = 1e6 / n
            cells = "".join(f" {w * us:>7.2f} ({c * us:>5.2f})" for w, c in (t_lib, t_ker, t_into))
            ratio = f" {t_lib[0] / t_ker[0]:>5.2f} ({t_lib[1] / t_ker[1]:>5.2f})"
            print(f"{route:<9} {n:>5}{cells}{ratio}  {rel:.2g}")
    print(f"medians of {args.repeats} interleaved runs")


if __name__ == "__main__":
    main()
