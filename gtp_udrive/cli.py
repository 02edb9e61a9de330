"""``gtp-udrive``: the command-line interface on top of gtp_env, agents and baselines.

Commands::

    gtp-udrive demo                      # the paper's three scenes, figures in out/demo/
    gtp-udrive simulate --scenario case2 --ego gtp --opponent gtp --out DIR
    gtp-udrive payoffs --scenario nominal    # every payoff term of the nominal strategies
    gtp-udrive train ...                 # stable-baselines3 baselines (baselines.train)
    gtp-udrive train --backend rllib ... # RLlib multi-agent PPO (baselines.rllib_train)
    gtp-udrive evaluate ...              # agent-vs-agent tournament (baselines.tournament)
    gtp-udrive highway-eval ...          # GTP-UDrive in highway-env (baselines.highway_eval)

Bad input (a ValueError, ConfigError or missing / misplaced file) is reported as one
line ``gtp-udrive <command>: error: <message>`` on stderr, exit status 2; set
``GTP_UDRIVE_TRACEBACK=1`` to get the traceback instead (:mod:`gtp_udrive.errors`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gtp_udrive.errors import TRACEBACK_ENV, run_cli

TERMS = (
    "Q",
    "f",
    "penalty",
    "I_safe",
    "I_eff",
    "safety_zone",
    "lane_boundary",
    "off_road",
    "curvature_excess",
    "infeasible",
)
"""The payoff terms ``gtp-udrive payoffs`` prints, in order (names of ``Payoff.terms``)."""


def payoff_report(scenario: str) -> str:
    """Every payoff term of both players for the scenario's nominal strategies."""
    from gtp_env.config import load_scenario
    from gtp_env.model.scene import evaluate, initial_scene

    cfg = load_scenario(scenario)
    scene = initial_scene(cfg, 0)
    pay, _, _ = evaluate(scene, scene.nominal("ego"), scene.nominal("opponent"))
    t = pay.t_min_gtc[0, 0]
    lines = [
        f"scenario {cfg.name!r}: nominal strategies (lane centre, cruise, no stop)",
        f"  collision: {bool(pay.collision[0, 0])}   min GTC (interaction): "
        f"{pay.min_gtc[0, 0]:.3f} m at t = {t:.2f} s",
    ]
    lines.append(f"  {'term':18s}{'ego':>14s}{'opponent':>14s}")
    e, o = pay.terms("ego"), pay.terms("opponent")
    for k in TERMS:
        lines.append(f"  {k:18s}{e[k]:14.4f}{o[k]:14.4f}")
    return "\n".join(lines)


def cmd_payoffs(args: argparse.Namespace) -> int:
    print(payoff_report(args.scenario))
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from gtp_udrive.simulate import describe, simulate

    summary = simulate(
        args.scenario,
        args.ego,
        args.opponent,
        args.out,
        args.mode,
        args.seed,
        certify_budget=args.certify_budget,
    )
    print(describe(summary))
    print(f"  figures and summary.json in {Path(args.out).resolve()}")
    return 0


DEMO_SCENES = ("nominal", "case1", "case2")


def cmd_demo(args: argparse.Namespace) -> int:
    """The paper's scenes: nominal (no GTP-UDrive: collision), case 1 and case 2 (GTP vs GTP)."""
    from gtp_env.checks import check_out_dir
    from gtp_udrive.simulate import check_certify_budget, describe, simulate

    # refuse bad input before printing anything
    check_certify_budget(args.certify_budget)
    root = check_out_dir(args.out)
    for name in DEMO_SCENES:
        check_out_dir(root / name)
    for name in ("nominal", "case1"):
        print(payoff_report(name))
        print()
    for name in DEMO_SCENES:
        summary = simulate(name, out=root / name, certify_budget=args.certify_budget)
        print(describe(summary))
        print(f"  figures: {(root / name).resolve()}/{{trajectories,gtc,speeds}}.png")
        print()
    return 0


FORWARDED = {
    "train": (
        "baselines.train",
        "train a stable-baselines3 baseline, or RLlib multi-agent PPO with --backend rllib",
    ),
    "evaluate": ("baselines.tournament", "agent-vs-agent tournament"),
    "highway-eval": ("baselines.highway_eval", "GTP-UDrive in highway-env's intersection"),
}
"""Commands whose arguments belong to another module's ``main(argv)``."""

TRAIN_BACKENDS = {"sb3": "baselines.train", "rllib": "baselines.rllib_train"}
"""``gtp-udrive train --backend``: the trainer's module (``sb3``, the default: PPO, SAC and
DQN of stable-baselines3; ``rllib``: RLlib multi-agent PPO, its own options)."""


def train_backend(argv: list[str]) -> tuple[str, list[str]]:
    """The trainer module ``gtp-udrive train``'s ``--backend`` names, and the arguments it
    takes (the SB3 trainer has no ``--backend`` option: the flag is dropped for it).

    Raises:
        ValueError: an unknown backend, or ``--backend`` without a value.
    """
    backend, rest, i = "sb3", [], 0
    while i < len(argv):
        arg = argv[i]
        if arg == "--backend" or arg.startswith("--backend="):
            if arg == "--backend":
                if i + 1 == len(argv):
                    raise ValueError(f"--backend needs a value: one of {list(TRAIN_BACKENDS)}")
                backend, i = argv[i + 1], i + 2
            else:
                backend, i = arg.partition("=")[2], i + 1
            continue
        rest.append(arg)
        i += 1
    if backend not in TRAIN_BACKENDS:
        raise ValueError(f"--backend must be one of {list(TRAIN_BACKENDS)}, got {backend!r}")
    if backend == "rllib":
        rest = ["--backend", "rllib", *rest]
    return TRAIN_BACKENDS[backend], rest


EPILOG = (
    f"Bad input is reported in one line (exit status 2); set {TRACEBACK_ENV}=1 for the "
    "full traceback."
)


def simulate_agents_help() -> str:
    """The agents ``simulate`` accepts (its ``--help`` epilog), named by the registry."""
    from agents.resolve import names_help

    return f"--ego / --opponent: {names_help()}."


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="gtp-udrive", description=__doc__.split("\n\n")[0], epilog=EPILOG
    )
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("demo", help="the paper's nominal case, case 1 and case 2, with figures")
    p.add_argument("--out", default="out/demo", help="output folder (default: out/demo)")
    p.add_argument(
        "--certify-budget",
        type=int,
        default=1024,
        help="samples per player of the J certificate (0: skip)",
    )
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser(
        "simulate",
        help="play two agents in a scenario, write figures + summary",
        epilog=f"{simulate_agents_help()} {EPILOG}",
    )
    p.add_argument("--scenario", default="case1", help="scenario name or YAML path")
    p.add_argument(
        "--ego",
        default=None,
        help="ego agent: name, shipped model, path.zip or rllib:checkpoint "
        "(default: the scenario's)",
    )
    p.add_argument(
        "--opponent",
        default=None,
        help="opponent agent: name, shipped model, path.zip or rllib:checkpoint "
        "(default: the scenario's)",
    )
    p.add_argument("--out", default="out/simulate", help="output folder")
    p.add_argument("--mode", default="one_shot", choices=("one_shot", "receding"))
    p.add_argument("--seed", type=int, default=0, help="episode seed, >= 0 (default 0)")
    p.add_argument(
        "--certify-budget",
        type=int,
        default=1024,
        help="samples per player of the J certificate (0: skip)",
    )
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("payoffs", help="payoff terms of the nominal strategies")
    p.add_argument("--scenario", default="nominal")
    p.set_defaults(func=cmd_payoffs)

    for name, (_module, text) in FORWARDED.items():
        sub.add_parser(name, help=f"{text} (see: gtp-udrive {name} --help)", add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``gtp-udrive``; the exit status."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0] in FORWARDED:
        import importlib

        if argv[0] == "train":
            return run_cli("gtp-udrive train", _train, argv[1:])
        module = importlib.import_module(FORWARDED[argv[0]][0])
        return run_cli(f"gtp-udrive {argv[0]}", module.main, argv[1:])
    args = build_parser().parse_args(argv)
    return run_cli(f"gtp-udrive {args.command}", lambda _: args.func(args), [])


def _train(argv: list[str]) -> int:
    """``gtp-udrive train``: the ``main`` of the trainer its ``--backend`` names."""
    import importlib

    module, rest = train_backend(argv)
    return importlib.import_module(module).main(rest)


if __name__ == "__main__":
    sys.exit(main())
