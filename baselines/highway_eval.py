"""GTP-UDrive on highway-env's intersection, against highway-env's own reference drivers.

Runs each policy of :mod:`agents.highway` (``gtp``: the GTP-UDrive agent
through :class:`~agents.highway.HighwayAdapter`; ``idm``: highway-env's IDM
driver with its priority rule at the wheel of the ego; ``constant``: keep the
speed; ``random``: random longitudinal commands) on the same seeded episodes
(``env.reset(seed=seed + i)``) and scores them on highway-env's own reward and
termination:

- success: the ego arrived (highway-env's ``has_arrived``, reported as
  ``info["rewards"]["arrived_reward"]``) without a crash;
- crash: ``info["crashed"]`` at any step; timeout: neither, at ``duration``;
- return: the sum of highway-env's rewards over the episode;
- time to arrive: highway-env's clock when the ego arrived (successes only);
- decision time: wall time of one ``policy.act(env)`` call (median).

Rates are given with their standard error ``sqrt(p (1 - p) / n)``, return and
time to arrive as mean +- standard deviation over episodes (each episode is
one seed). Output: a Markdown table (printed), and in ``out``
``highway_eval.md``, ``highway_eval.csv`` (one row per policy),
``highway_eval_episodes.csv`` (one row per episode) and ``run.json`` (the
arguments and the command line), each written atomically.

Usage (``gtp-udrive highway-eval`` is the entry point; ``python -m baselines.highway_eval``
runs the same :func:`main`)::

    gtp-udrive highway-eval --episodes 100 --seed 0 --env intersection-v0 \\
        --out runs/highway --policies gtp,idm,constant,random
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

from gtp_env.io import atomic_path

DEFAULT_POLICIES = ("gtp", "idm", "constant", "random")
"""Policies evaluated by default (names of :data:`agents.highway.POLICIES`)."""
ENV_IDS = ("intersection-v0", "intersection-v1")
"""highway-env ids the command line accepts."""

EPISODE_FIELDS = (
    "policy",
    "episode",
    "seed",
    "success",
    "crashed",
    "arrived",
    "timeout",
    "return",
    "steps",
    "time",
    "time_to_arrive",
    "decision_ms_median",
    "shield_rate",
    "wait_s",
    "wait_for",
    "wait_priority",
    "wait_ttc",
    "wait_by",
    "stop_s",
    "v_after_wait",
)
"""Columns of ``highway_eval_episodes.csv``; the ``wait_*``, ``stop_s`` and ``v_after_wait``
columns are the adapter's diagnosis of its waits (:func:`agents.highway.wait_diagnosis`;
empty for policies without one)."""
SUMMARY_FIELDS = (
    "policy",
    "episodes",
    "success_rate",
    "success_se",
    "crash_rate",
    "crash_se",
    "timeout_rate",
    "return_mean",
    "return_std",
    "arrive_time_mean",
    "arrive_time_std",
    "arrived",
    "decision_ms_median",
    "shield_rate",
    "wait_s_mean",
)


@dataclass
class HighwayEvalResults:
    """What :func:`run_highway_eval` measured."""

    env_id: str
    seed: int
    episodes: int
    summary: list[dict[str, Any]]
    """One row per policy (:data:`SUMMARY_FIELDS`)."""
    rows: list[dict[str, Any]] = field(default_factory=list)
    """One row per episode (:data:`EPISODE_FIELDS`)."""
    wall_time: float = 0.0
    """Wall time of the whole run [s]."""

    def markdown(self) -> str:
        """The results table in Markdown."""
        return markdown_table(self)


# --------------------------------------------------------------------------- #
# One episode
# --------------------------------------------------------------------------- #


def play_episode(env: Any, policy: Any, seed: int) -> dict[str, Any]:
    """Play one seeded episode of ``policy`` on ``env``; its row of :data:`EPISODE_FIELDS`.

    Args:
        env: a highway-env intersection (:func:`agents.highway.make_highway_env`).
        policy: ``reset(seed)`` / ``act(env) -> action``.
        seed: the episode seed (``env.reset(seed=seed)`` and ``policy.reset(seed=seed)``).
    """
    env.reset(seed=seed)
    policy.reset(seed=seed)
    u = env.unwrapped
    total, steps, crashed, arrived_at = 0.0, 0, False, math.nan
    terminated = truncated = False
    decisions: list[float] = []
    while not (terminated or truncated):
        t0 = time.perf_counter()
        action = policy.act(env)
        decisions.append(time.perf_counter() - t0)
        _, reward, terminated, truncated, info = env.step(action)
        total += float(reward)
        steps += 1
        crashed = crashed or bool(info.get("crashed", False))
        if math.isnan(arrived_at) and bool(info.get("rewards", {}).get("arrived_reward", 0.0)):
            arrived_at = float(u.time)
    arrived = not math.isnan(arrived_at)
    made = getattr(policy, "decisions", None)
    shield = (
        float(np.mean([d.shielded for d in made]))
        if made and hasattr(made[0], "shielded")
        else math.nan
    )
    diagnose = getattr(policy, "diagnosis", None)
    period = 1.0 / float(getattr(u, "config", {}).get("policy_frequency", 1))
    wait = diagnose(period) if callable(diagnose) else {}
    return {
        **{k: wait.get(k, "") for k in EPISODE_FIELDS if k.startswith(("wait_", "stop_", "v_"))},
        "seed": seed,
        "success": arrived and not crashed,
        "crashed": crashed,
        "arrived": arrived,
        "timeout": not arrived and not crashed,
        "return": total,
        "steps": steps,
        "time": float(u.time),
        "time_to_arrive": arrived_at if arrived and not crashed else math.nan,
        "decision_ms_median": 1e3 * float(np.median(decisions)) if decisions else math.nan,
        "shield_rate": shield,
        "_decisions": decisions,
    }


# --------------------------------------------------------------------------- #
# The evaluation
# --------------------------------------------------------------------------- #


def _rate(flags: Sequence[bool]) -> tuple[float, float]:
    n = len(flags)
    p = float(np.mean(flags)) if n else math.nan
    return p, math.sqrt(p * (1.0 - p) / n) if n else math.nan


def _mean_std(values: Sequence[float]) -> tuple[float, float]:
    v = np.asarray([x for x in values if not math.isnan(x)], dtype=np.float64)
    if v.size == 0:
        return math.nan, math.nan
    return float(v.mean()), float(v.std(ddof=1)) if v.size > 1 else 0.0


def summarize(policy: str, rows: Sequence[Mapping[str, Any]], decisions: Sequence[float]) -> dict:
    """One policy's summary row (:data:`SUMMARY_FIELDS`) from its episode rows."""
    succ, succ_se = _rate([r["success"] for r in rows])
    crash, crash_se = _rate([r["crashed"] for r in rows])
    ret_m, ret_s = _mean_std([r["return"] for r in rows])
    arr_m, arr_s = _mean_std([r["time_to_arrive"] for r in rows])
    shield = [r["shield_rate"] for r in rows if not math.isnan(r["shield_rate"])]
    waits = [r["wait_s"] for r in rows if isinstance(r.get("wait_s"), (int, float))]
    return {
        "policy": policy,
        "episodes": len(rows),
        "success_rate": succ,
        "success_se": succ_se,
        "crash_rate": crash,
        "crash_se": crash_se,
        "timeout_rate": float(np.mean([r["timeout"] for r in rows])) if rows else math.nan,
        "return_mean": ret_m,
        "return_std": ret_s,
        "arrive_time_mean": arr_m,
        "arrive_time_std": arr_s,
        "arrived": int(sum(not math.isnan(r["time_to_arrive"]) for r in rows)),
        "decision_ms_median": 1e3 * float(np.median(decisions)) if decisions else math.nan,
        "shield_rate": float(np.mean(shield)) if shield else math.nan,
        "wait_s_mean": float(np.mean(waits)) if waits else math.nan,
    }


def check_arguments(
    episodes: Any, seed: Any, env_config: Mapping[str, Any] | None, out: Any
) -> None:
    """Refuse bad numeric arguments and an unusable ``out`` before any episode runs.

    Raises:
        ValueError: naming the option, the value and what was expected.
    """
    from gtp_env.checks import check_int

    check_int("episodes (--episodes)", episodes, 1)
    check_int("seed (--seed)", seed, 0)
    duration = (env_config or {}).get("duration")
    if duration is not None and (
        isinstance(duration, bool)
        or not isinstance(duration, (int, float))
        or not math.isfinite(duration)
        or duration <= 0
    ):
        raise ValueError(
            f"duration (--duration) must be a positive number of seconds, got {duration!r}"
        )
    if out is not None:
        from gtp_env.checks import check_out_dir

        check_out_dir(out)


def run_highway_eval(
    episodes: int = 100,
    seed: int = 0,
    env_id: str = "intersection-v0",
    policies: Sequence[str] | str = DEFAULT_POLICIES,
    out: str | os.PathLike | None = None,
    progress: bool = True,
    *,
    route: str | None = "left",
    env_config: Mapping[str, Any] | None = None,
    policy_kwargs: Mapping[str, Mapping[str, Any]] | None = None,
) -> HighwayEvalResults:
    """Evaluate policies on highway-env's intersection over the same seeded episodes.

    Args:
        episodes: episodes per policy, >= 1 (seeds ``seed, ..., seed + episodes - 1``).
        seed: first episode seed, >= 0.
        env_id: ``"intersection-v0"`` (meta actions) or ``"intersection-v1"`` (continuous).
        policies: names from :data:`agents.highway.POLICIES` (a comma-separated
            string is accepted).
        out: folder for the Markdown, the CSVs and ``run.json`` (None: write nothing);
            refused up front if it exists as a file.
        progress: show a tqdm progress bar.
        route: the ego's route (``"left"``: highway-env's default destination).
        env_config: further highway-env config entries (e.g. ``{"duration": 5}``).
        policy_kwargs: keyword arguments per policy name (e.g.
            ``{"gtp": {"n_threats": 1}}``).

    Returns:
        The :class:`HighwayEvalResults` (its ``markdown()`` is the table).

    Raises:
        ValueError: a bad argument (:func:`check_arguments`, unknown policies), before
            any episode runs.
    """
    check_arguments(episodes, seed, env_config, out)
    from agents.highway import POLICIES, make_highway_env, make_policy

    names = (
        [p.strip() for p in policies.split(",")] if isinstance(policies, str) else list(policies)
    )
    unknown = [p for p in names if p not in POLICIES]
    if unknown:
        raise ValueError(f"unknown policies {unknown}; expected names from {sorted(POLICIES)}")
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    summary: list[dict[str, Any]] = []
    bar = tqdm(
        total=episodes * len(names),
        desc="highway-eval",
        disable=not progress,
        unit="episode",
        dynamic_ncols=True,
    )
    try:
        for name in names:
            env = make_highway_env(env_id, route=route, config=dict(env_config or {}))
            policy = make_policy(name, route=route, **dict((policy_kwargs or {}).get(name, {})))
            mine, decisions = [], []
            for i in range(episodes):
                bar.set_postfix_str(name)
                row = play_episode(env, policy, seed + i)
                decisions += row.pop("_decisions")
                row = {"policy": name, "episode": i, **row}
                mine.append(row)
                bar.update(1)
            env.close()
            rows += mine
            summary.append(summarize(name, mine, decisions))
    finally:
        bar.close()
    res = HighwayEvalResults(
        env_id=env_id,
        seed=seed,
        episodes=episodes,
        summary=summary,
        rows=rows,
        wall_time=time.perf_counter() - t0,
    )
    if out is not None:
        write_results(
            res,
            out,
            args={
                "episodes": episodes,
                "seed": seed,
                "env_id": env_id,
                "policies": names,
                "route": route,
                "env_config": dict(env_config or {}),
                "policy_kwargs": {k: dict(v) for k, v in (policy_kwargs or {}).items()},
            },
        )
    return res


# --------------------------------------------------------------------------- #
# Output
# --------------------------------------------------------------------------- #


def _fmt(x: float, digits: int = 2) -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{digits}f}"


def markdown_table(res: HighwayEvalResults) -> str:
    """The summary as a Markdown table, with a caption line."""
    head = (
        "| policy | episodes | success | crash | timeout | return | time to arrive [s] "
        "| decision [ms] |"
    )
    lines = [
        f"`{res.env_id}`, seeds {res.seed}..{res.seed + res.episodes - 1} (one episode per "
        "seed); rates +- standard error, return and time to arrive mean +- sd over episodes, "
        "decision time median.",
        "",
        head,
        "|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for s in res.summary:
        arrive = (
            f"{_fmt(s['arrive_time_mean'], 1)} +- {_fmt(s['arrive_time_std'], 1)} (n={s['arrived']})"
            if s["arrived"]
            else "n/a (n=0)"
        )
        lines.append(
            f"| {s['policy']} | {s['episodes']} | {_fmt(s['success_rate'])} +- {_fmt(s['success_se'])} "
            f"| {_fmt(s['crash_rate'])} +- {_fmt(s['crash_se'])} | {_fmt(s['timeout_rate'])} "
            f"| {_fmt(s['return_mean'])} +- {_fmt(s['return_std'])} | {arrive} "
            f"| {_fmt(s['decision_ms_median'], 1)} |"
        )
    return "\n".join(lines) + "\n"


def _csv_text(rows: Sequence[Mapping[str, Any]], fields: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=list(fields), extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: (int(v) if isinstance(v, (bool, np.bool_)) else v) for k, v in r.items()})
    return buf.getvalue()


def _write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`gtp_env.io.atomic_path`); the path."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return path


def write_results(
    res: HighwayEvalResults, out: str | os.PathLike, args: Mapping[str, Any] | None = None
) -> dict[str, Path]:
    """Write the table, both CSVs and ``run.json`` into ``out``; the paths by kind."""
    out = Path(out)
    run = {"args": dict(args or {}), "command": sys.argv, "wall_time_s": res.wall_time}
    return {
        "markdown": _write_text(out / "highway_eval.md", res.markdown()),
        "summary": _write_text(out / "highway_eval.csv", _csv_text(res.summary, SUMMARY_FIELDS)),
        "episodes": _write_text(
            out / "highway_eval_episodes.csv", _csv_text(res.rows, EPISODE_FIELDS)
        ),
        "run": _write_text(out / "run.json", json.dumps(run, indent=2, default=str) + "\n"),
    }


# --------------------------------------------------------------------------- #
# Command line
# --------------------------------------------------------------------------- #


def build_parser(parser: argparse.ArgumentParser | None = None) -> argparse.ArgumentParser:
    """The ``highway-eval`` arguments (on ``parser`` if given, e.g. a CLI sub-command)."""
    p = parser or argparse.ArgumentParser(
        prog="gtp-udrive highway-eval", description=__doc__.split("\n\n")[0]
    )
    p.add_argument(
        "--episodes", type=int, default=100, help="episodes per policy, >= 1 (default 100)"
    )
    p.add_argument("--seed", type=int, default=0, help="first episode seed, >= 0 (default 0)")
    p.add_argument("--env", default="intersection-v0", choices=ENV_IDS, help="highway-env id")
    p.add_argument("--out", default=None, help="folder for the table, CSVs and run.json")
    p.add_argument(
        "--policies",
        default=",".join(DEFAULT_POLICIES),
        help="comma-separated policies (default gtp,idm,constant,random)",
    )
    p.add_argument(
        "--route",
        default="left",
        choices=("left", "straight", "right", "random"),
        help="the ego's route (default left; random: highway-env draws it)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=None,
        help="highway-env episode duration [s], > 0 (default: the env's, 13 s)",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run :func:`run_highway_eval` from command-line arguments and print the table."""
    args = build_parser().parse_args(argv)
    return run_from_args(args)


def run_from_args(args: argparse.Namespace) -> int:
    """Run the evaluation for parsed :func:`build_parser` arguments; print the table."""
    cfg = {} if args.duration is None else {"duration": args.duration}
    res = run_highway_eval(
        episodes=args.episodes,
        seed=args.seed,
        env_id=args.env,
        policies=args.policies,
        out=args.out,
        progress=not args.no_progress,
        route=None if args.route == "random" else args.route,
        env_config=cfg,
    )
    print(res.markdown(), end="")
    if args.out:
        print(f"\nwritten to {Path(args.out) / 'highway_eval.md'} (+ CSVs, run.json)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
