"""How much the rear reach of the safety-zone prefilter changes the payoffs (issue 20).

Both pair kernels skip the instants where no vertex of the other box can be inside a
player's zone. Until the fix they bounded the zone by ``D + r`` (the front semi-axis plus
the other box's circumradius); below ``d_safe / TTC`` = 0.1 m/s the rear semi-axis
``L/2 + d_safe`` is longer than ``D``, so corners just behind a (nearly) stopped car were
skipped. This script measures, with the direct evaluation (every vertex at every
instant, :func:`gtp_env.geometry.ellipse_value` with the rear semi-axis), which pairs of
strategies the old bound got wrong and by how much, on the tournament's scenes (the
scene seeds of ``gtp-udrive evaluate``, seed set 0):

- ``random``: strategies drawn as the ``random`` agent draws them (uniform actions);
- ``slow``: close, slow starts (ego 5-25 m at 1-6 m/s, opponent 2-20 m at 1-6 m/s) and
  cruise speeds in [0, 0.5] m/s for one player in each half of the pairs: cars that
  stop in or by the box, where the rear semi-axis is the longer one.

The payoff kernels now give the direct values (``tests/kernels/test_pair_oracle.py``);
for the tournament's own episodes and the solver's equilibria the change is measured by
``benchmarks/term_shares.py`` run before and after (docs/fidelity.md)::

    PYTHONPATH=. python benchmarks/zone_reach.py --scenes 50 --strategies 48
"""

from __future__ import annotations

import argparse

import numpy as np
from tqdm import tqdm

from gtp_env.config import load_scenario
from gtp_env.geometry import box_corners, ellipse_value, rear_semi_axis
from gtp_env.model.scene import evaluate, initial_scene
from gtp_env.model.strategy import V_C, action_to_strategy, agent_bounds


def zones(owner, other, cfg) -> tuple[np.ndarray, np.ndarray]:
    """The owner's zone violation (N, M) against the other's vertices: directly, and with
    the old reach ``D + r`` (instants farther apart skipped)."""
    veh_o, veh_x = owner.vehicle, other.vehicle
    D = 0.5 * veh_o.length + cfg.safety.ttc * owner.v  # eq. 12, (N, T)
    d = 0.5 * veh_o.width + cfg.safety.d_safe
    rear = rear_semi_axis(veh_o.length, cfg.safety.d_safe)
    corners = box_corners(other.x, other.y, other.theta, veh_x.length, veh_x.width)
    val = ellipse_value(corners[None], owner.x[:, None], owner.y[:, None],
                        owner.theta[:, None], D[:, None], d,
                        semi_major_rear=rear).max(axis=3)  # (N, M, T)  # fmt: skip
    r = 0.5 * np.hypot(veh_x.length, veh_x.width)
    dist = np.hypot(owner.x[:, None] - other.x[None], owner.y[:, None] - other.y[None])
    old = np.where(dist < D[:, None] + r, val, 0.0)
    return np.maximum(val.max(axis=2), 0.0), np.maximum(old.max(axis=2), 0.0)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--scenes", type=int, default=50, help="tournament scenes (seed set 0)")
    p.add_argument("--strategies", type=int, default=48, help="strategies per player and scene")
    args = p.parse_args(argv)
    if args.scenes < 1 or args.strategies < 1:
        p.error(f"--scenes and --strategies must be >= 1, got {args.scenes}, {args.strategies}")
    cfg = load_scenario("default")
    seeds = np.random.SeedSequence([0, 0]).generate_state(args.scenes).tolist()
    slow_cfg = load_scenario("default", ego={"distance": [5, 25], "speed": [1, 6]},
                             opponent={"distance": [2, 20], "speed": [1, 6]})  # fmt: skip
    pay_cfg = cfg.payoff
    for kind in ("random", "slow"):
        pairs = changed = understated = 0
        dq: list[float] = []
        scfg = cfg if kind == "random" else slow_cfg
        for seed in tqdm(seeds, desc=kind):
            rng = np.random.default_rng(seed)
            scene = initial_scene(scfg, seed)
            n = args.strategies
            se = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "ego"))
            so = action_to_strategy(rng.uniform(-1, 1, (n, 6)), *agent_bounds(cfg, "opponent"))
            if kind == "slow":  # the ego crawls or stops in half the rows, the opponent in half
                se[: n // 2, V_C] = rng.uniform(0.0, 0.5, n // 2)
                so[n // 2 :, V_C] = rng.uniform(0.0, 0.5, n - n // 2)
            pay, ego, opp = evaluate(scene, se, so)
            for agent, owner, other in (("ego", ego, opp), ("opponent", opp, ego)):
                new, old = zones(owner, other, cfg)
                if agent == "opponent":
                    new, old = new.T, old.T
                pp = pay.player(agent)
                np.testing.assert_allclose(pp.safety_zone, new, atol=1e-9)  # the kernels: direct
                # Q with the old zone: the same terms, C = max(zone, lane, off-road, curvature)
                c_old = np.maximum.reduce([old, pp.lane_boundary, pp.off_road, pp.curvature_excess])
                c_old = np.where(
                    pp.infeasible, np.maximum(c_old, pay_cfg.infeasible_violation), c_old
                )
                q_old = pp.f + pay_cfg.penalty_lambda * np.maximum(c_old, 0.0)
                pairs += new.size
                understated += int((new > old + 1e-9).sum())
                hit = np.abs(pp.Q - q_old) > 1e-9 * np.maximum(1.0, np.abs(pp.Q))
                changed += int(hit.sum())
                dq += (pp.Q - q_old)[hit].tolist()
        print(f"{kind}: of {pairs} player-pairs, {understated} had a zone the old reach "
              f"understated and {changed} ({100 * changed / pairs:.3f}%) another Q; Q (direct) "
              f"- Q (old reach): median {np.median(dq) if dq else 0:.3g}, max "
              f"{max(dq) if dq else 0:.3g}")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
