"""``gtp-udrive``: the command-line interface on top of gtp_env, agents and baselines."""

from __future__ import annotations

import argparse
import sys

TERMS = ("Q", "f", "penalty", "I_safe", "I_eff", "safety_zone", "lane_boundary", "off_road",
         "curvature_excess", "infeasible")  # fmt: skip


def _payoff_report(scenario: str) -> str:
    from gtp_env.config import load_scenario
    from gtp_env.scene import evaluate, initial_scene

    cfg = load_scenario(scenario)
    scene = initial_scene(cfg, 0)
    pay, _, _ = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    lines = [f"scenario {cfg.name!r}: nominal strategies (lane centre, cruise, no stop)",
             f"  collision: {bool(pay.collision[0, 0])}   min GTC: {pay.min_gtc[0, 0]:.3f} m "
             f"at t = {pay.t_min_gtc[0, 0]:.2f} s"]  # fmt: skip
    lines.append(f"  {'term':18s}{'ego':>14s}{'opponent':>14s}")
    e, o = pay.terms("ego"), pay.terms("opponent")
    for k in TERMS:
        lines.append(f"  {k:18s}{e[k]:14.4f}{o[k]:14.4f}")
    return "\n".join(lines)


def cmd_demo(args: argparse.Namespace) -> int:
    for name in ("nominal", "case1"):
        print(_payoff_report(name))
        print()
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="gtp-udrive", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="run the main job on its built-in defaults")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
