"""Where a planned stop comes to rest: the speed plan's stop against its 0.5 m margin.

A wait ``tau > 0`` stops the vehicle with its front bumper ``STOP_MARGIN`` (0.5 m) before
the stop line (DESIGN.md section 5). This script rolls out random strategies with a wait
(both players' routes, random waypoints in the box, cruise speeds 0-13 m/s, waits
0.5-4 s) from random starts (3-60 m before the line at 0-13 m/s) and reports, over the
stops the plan makes, how far past its stop position each comes to rest, separately for
the stops it can plan at its braking ``BRAKE_MARGIN * b_max`` and for the marginal ones
that need more (up to ``b_max``). ``tests/model/test_speed_oracle.py`` asserts the bounds::

    PYTHONPATH=. python benchmarks/stop_landing.py --strategies 3000
"""

from __future__ import annotations

import argparse

import numpy as np

from gtp_env.config import load_scenario
from gtp_env.model.rollout import (
    BRAKE_MARGIN,
    STOP_MARGIN,
    STOP_REACH,
    plan_strategies,
    stop_position,
)
from gtp_env.model.strategy import TAU, agent_bounds


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--strategies", type=int, default=3000, help="per player")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args(argv)
    if args.strategies < 1:
        p.error(f"--strategies must be >= 1, got {args.strategies}")
    cfg = load_scenario("default")
    rng = np.random.default_rng(args.seed)
    n = args.strategies
    for agent in ("ego", "opponent"):
        veh = cfg.player(agent).vehicle
        lo, hi = agent_bounds(cfg, agent)
        strategies = lo + rng.random((n, 6)) * (hi - lo)
        strategies[:, TAU] = rng.uniform(0.5, 4.0, n)
        s0, v0 = -rng.uniform(3.0, 60.0, n), rng.uniform(0.0, 13.0, n)
        plan = plan_strategies(cfg, agent, strategies, s0, v0)
        s_stop = stop_position(veh)
        past = {"plannable": [], "marginal": []}
        for i in range(n):
            if plan.stop_skipped[i]:
                continue
            rest = np.flatnonzero((plan.v[i, 1:] == 0.0) & (plan.s[i, 1:] >= s_stop - STOP_REACH))
            if not rest.size:  # it does not reach the line within the horizon
                continue
            kind = (
                "plannable"
                if v0[i] ** 2 / (2 * BRAKE_MARGIN * veh.b_max) <= s_stop - s0[i]
                else "marginal"
            )
            past[kind].append(plan.s[i, rest[0] + 1] - s_stop)
        for kind, values in past.items():
            if not values:
                continue
            x = np.array(values)
            print(f"{agent} {kind}: {x.size} stops; past the stop position [m]: min {x.min():.3f}, "
                  f"median {np.median(x):.3f}, p95 {np.percentile(x, 95):.3f}, max {x.max():.3f}; "
                  f"front bumper {STOP_MARGIN - x.max():.2f} to {STOP_MARGIN - x.min():.2f} m before "
                  "the line (negative: past it)")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
