"""Train a safety critic for a one-shot DQN run and attach it to the run's model.

The critic (:class:`agents.safety.SafetyCritic`) learns, from the observation alone, the
probability that each lattice row is unsafe against the run's opponent (against a
mixture: against any of its members): a collision, or a payoff above
:data:`agents.safety.UNSAFE_Q`. Its data is the env's outcome of *every*
row from each of its scenes (uniform exploration: one env step per scene and row), on
the run's own scene pool, whose opponent answers the run cached, and ``--extra-scenes``
more drawn from the training seed (the opponent's answers solved once, as the trainer
pre-solves its pool). The DQN itself is not retrained: the shielded model is the run's
``model.zip`` with the critic stored in it (its attribute ``safety_critic``), which
:class:`agents.sb3_agent.SB3Agent` applies when it plays the model.

::

    python -m baselines.safety_critic runs/h18k/dqn_oneshot_discrete_vs_gtp_seeds.json \\
        --extra-scenes 4000 --out runs/h18m

writes, per seed, the run folder ``runs/h18m/dqn_oneshot_discrete_vs_gtp_shielded_seed<k>``
(``model.zip`` with the critic, the run's ``args.yml`` and ``config.yml``, ``critic.json``)
and the series' manifest ``dqn_oneshot_discrete_vs_gtp_shielded_seeds.json``, which
:mod:`baselines.heldout` plays like any other series (a single run folder works too).
The extra scenes come from ``np.random.default_rng([seed, CRITIC_STREAM])``;
``critic.json`` lists every critic scene, and :func:`baselines.heldout.run_scene_seeds`
counts them among the run's scenes, so held-out scenes are checked disjoint from them.
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from agents.safety import SafetyCritic, unsafe_rows

CRITIC_STREAM = 7
"""Second word of the extra scenes' seed sequence, ``[training seed, CRITIC_STREAM]``."""
HIDDEN = (256, 256, 256)
"""The critic's hidden layers (ReLU)."""
EPOCHS = 60
"""Passes over the critic's data (cosine-annealed Adam, learning rate 1e-3, batch 256)."""
CRITIC_RECORD = "critic.json"
"""The shielded run folder's record of the critic: its scenes, label share, times."""
THRESHOLD = 0.02
"""Rows with an unsafe probability at or above this are refused. Chosen by a 3-fold
cross-validation over three training pools of 4,000 scenes each (issue 18, 2026-12-24;
docs/rl.md): the lowest mean Q without an unsafe pick."""


def run_setup(run_dir: str | Path) -> dict[str, Any]:
    """A training run's seed, env, lattice, opponent and scene pool, from its folder."""
    from baselines.heldout import run_scene_seeds
    from baselines.train import EVAL_SEED0

    run_dir = Path(run_dir)
    if (run_dir / CRITIC_RECORD).is_file():
        raise ValueError(f"{run_dir} is a shielded run already; give the DQN's own run folder")
    for name in ("args.yml", "config.yml", "model.zip"):
        if not (run_dir / name).is_file():
            raise FileNotFoundError(
                f"{run_dir / name} not found: expected a one-shot DQN run folder of baselines.train"
            )
    args = yaml.safe_load((run_dir / "args.yml").read_text())
    config = yaml.safe_load((run_dir / "config.yml").read_text())
    env_id, entry = next(iter(config.items()))
    if args.get("algo", "").lower() != "dqn":
        raise ValueError(f"{run_dir}: a safety critic shields a DQN run, not {args.get('algo')!r}")
    n_eval = int(entry.get("n_eval_episodes", 20))
    eval_seeds = set(range(EVAL_SEED0, EVAL_SEED0 + n_eval))
    return {
        "seed": int(args["seed"]),
        "env_id": env_id,
        "env_kwargs": dict(entry.get("env_kwargs") or {}),
        "opponent": args["opponent"],
        "opponent_kwargs": dict(entry.get("opponent_kwargs") or {}),
        "pool": sorted(run_scene_seeds(run_dir) - eval_seeds),
    }


def critic_scenes(setup: dict[str, Any], extra: int) -> list[int]:
    """The run's pool, then ``extra`` new scene seeds of its training seed's critic stream."""
    if extra < 0:
        raise ValueError(f"extra scenes must be >= 0, got {extra!r}")
    pool = list(setup["pool"])
    rng = np.random.default_rng([setup["seed"], CRITIC_STREAM])
    taken = set(pool)
    new: list[int] = []
    while len(new) < extra:
        s = int(rng.integers(0, 2**31 - 1))
        if s not in taken:
            taken.add(s)
            new.append(s)
    return pool + new


def opponents_of(setup: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """The fixed opponents whose answers the critic learns: the run's opponent, or every
    member of its mixture (with a positive weight)."""
    from baselines.mixture import MIXTURE, members_of

    kwargs = setup["opponent_kwargs"]
    if setup["opponent"] != MIXTURE:
        return [(setup["opponent"], kwargs)]
    members = kwargs.get("members")
    weights = members if isinstance(members, dict) else {}
    member_kwargs = dict(kwargs.get("member_kwargs") or {})
    return [
        (m, dict(member_kwargs.get(m) or {}))
        for m in members_of(kwargs)
        if float(weights.get(m, 1.0)) > 0
    ]


LABELS = ("ego", "both")
"""What "unsafe" covers: the ego's collision or Q > 1 (``ego``), or also a crossing into the
other car's safety zone (``both``: its safety-zone penalty, eq. 15, above 0)."""


def experience(
    run_dir: str | Path,
    seeds: Sequence[int],
    processes: int = 2,
    progress: bool = True,
    label: str = "ego",
) -> dict[str, Any]:
    """Every lattice row's outcome from each scene against each of the run's opponents
    (:func:`opponents_of`; :func:`baselines.lattice_oracle.payoff_table`), their answers
    solved once (the run's cached ``gtp`` answers reused).

    Returns:
        ``{"obs" (N, d), "unsafe" (N, K): unsafe against any of them, "per_opponent":
        {name: share of unsafe rows}}``.
    """
    from agents.cached import CachedAgent, precompute_actions
    from baselines.lattice_oracle import payoff_table
    from baselines.mixture import cached_member

    if label not in LABELS:
        raise ValueError(f"label must be one of {LABELS}, got {label!r}")
    setup = run_setup(run_dir)
    cached = cached_member(setup["opponent"], setup["opponent_kwargs"])
    obs, unsafe, shares = None, None, {}
    for name, kwargs in opponents_of(setup):
        known = {}
        cache = Path(run_dir) / "opponent_cache.json"
        if cached is not None and (name, kwargs) == cached and cache.is_file():
            known = CachedAgent.load_table(cache)  # the run's pre-solved gtp answers
        known.update(
            precompute_actions(
                name,
                setup["env_id"],
                seeds,
                agent_kwargs=kwargs,
                env_kwargs=setup["env_kwargs"],
                processes=processes,
                progress=progress,
                known=known,
            )
        )
        table = payoff_table(
            seeds,
            setup["env_kwargs"].get("lattice"),
            opponent=None,
            reference=None,
            processes=processes,
            known=known,
            progress=progress,
        )
        bad = unsafe_rows(
            table["Q"],
            table["collision"],
            table["opponent_safety_zone"] if label == "both" else None,
        )
        obs = table["obs"] if obs is None else obs
        unsafe = bad if unsafe is None else unsafe | bad
        shares[name] = float(bad.mean())
    return {"obs": obs, "unsafe": unsafe, "per_opponent": shares}


def fit_critic(
    obs: np.ndarray,
    unsafe: np.ndarray,
    *,
    hidden: Sequence[int] = HIDDEN,
    epochs: int = EPOCHS,
    seed: int = 0,
    threshold: float = THRESHOLD,
    info: dict[str, Any] | None = None,
) -> SafetyCritic:
    """A multi-label logistic MLP ``obs (N, d) -> unsafe (N, K)``, trained with torch.

    Deterministic for a given ``seed`` (one torch thread).
    """
    import torch

    obs = np.asarray(obs, np.float32)
    unsafe = np.asarray(unsafe, bool)
    if obs.ndim != 2 or unsafe.shape[0] != obs.shape[0] or unsafe.ndim != 2:
        raise ValueError(f"obs (N, d) and unsafe (N, K) expected, got {obs.shape}, {unsafe.shape}")
    if epochs < 1:
        raise ValueError(f"epochs must be >= 1, got {epochs!r}")
    y = torch.from_numpy(unsafe.astype(np.float32))

    def loss(out: Any, b: Any) -> Any:
        return torch.nn.functional.binary_cross_entropy_with_logits(out, y[b])

    sizes = [obs.shape[1], *hidden, unsafe.shape[1]]
    net = train_mlp(obs, sizes, loss, epochs=epochs, seed=seed)
    linear = [m for m in net if isinstance(m, torch.nn.Linear)]
    return SafetyCritic(
        weights=tuple(m.weight.detach().numpy().T.copy() for m in linear),
        biases=tuple(m.bias.detach().numpy().copy() for m in linear),
        threshold=threshold,
        info={"hidden": list(hidden), "epochs": epochs, "seed": int(seed), **(info or {})},
    )


def mlp(sizes: Sequence[int]) -> Any:
    """``Linear, ReLU, ..., Linear`` through layer widths ``sizes`` (inputs first): the
    layout of SB3's ``QNetwork.q_net``."""
    import torch

    layers: list[Any] = []
    for i in range(len(sizes) - 1):
        layers.append(torch.nn.Linear(int(sizes[i]), int(sizes[i + 1])))
        if i < len(sizes) - 2:
            layers.append(torch.nn.ReLU())
    return torch.nn.Sequential(*layers)


def train_mlp(
    x: np.ndarray,
    sizes: Sequence[int],
    batch_loss: Any,
    *,
    epochs: int,
    lr: float = 1e-3,
    seed: int = 0,
    batch: int = 256,
    progress: bool = False,
) -> Any:
    """An :func:`mlp` of ``sizes`` fitted on inputs ``x`` (N, d): Adam at ``lr``, annealed
    to 0 over ``epochs`` (cosine), minibatches of ``batch`` rows drawn without replacement,
    each scored by ``batch_loss(net(x[b]), b)`` (``b`` the rows' indices). Deterministic for
    a given ``seed`` (one torch thread while it trains)."""
    import torch
    from tqdm.auto import tqdm

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        gen = torch.Generator().manual_seed(int(seed))
        torch.manual_seed(int(seed))
        net = mlp(sizes)
        opt = torch.optim.Adam(net.parameters(), lr)
        sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs)
        xt = torch.from_numpy(np.asarray(x, np.float32))
        for _ in tqdm(range(epochs), desc="epochs", disable=not progress):
            perm = torch.randperm(len(xt), generator=gen)
            for j in range(0, len(perm), batch):
                b = perm[j : j + batch]
                loss = batch_loss(net(xt[b]), b)
                opt.zero_grad()
                loss.backward()
                opt.step()
            sched.step()
    finally:
        torch.set_num_threads(threads)
    return net


def attach(model_path: str | Path, critic: SafetyCritic, out_path: str | Path) -> Path:
    """Write the DQN of ``model_path`` with ``critic`` stored in it to ``out_path`` (atomically)."""
    from stable_baselines3 import DQN

    from gtp_env.io import atomic_path

    model = DQN.load(model_path, device="cpu")
    if model.action_space.n != critic.n_rows:
        raise ValueError(
            f"the critic scores {critic.n_rows} rows, the model has {model.action_space.n}"
        )
    if model.observation_space.shape[0] != critic.n_inputs:
        raise ValueError(
            f"the critic takes {critic.n_inputs} inputs, the model observes "
            f"{model.observation_space.shape[0]}"
        )
    model.safety_critic = critic.spec()
    out_path = Path(out_path)
    if out_path.suffix != ".zip":
        raise ValueError(f"the shielded model's path must end in .zip, got {out_path}")
    with atomic_path(out_path) as tmp:
        model.save(tmp)
    return out_path


def shielded_name(run_dir: str | Path) -> str:
    """``<series>_shielded_seed<k>`` for a run folder ``<series>_seed<k>``, else ``<name>_shielded``."""
    m = re.fullmatch(r"(.*)_seed(\d+)", Path(run_dir).name)
    return f"{m[1]}_shielded_seed{m[2]}" if m else f"{Path(run_dir).name}_shielded"


def shield_run(
    run_dir: str | Path,
    out_dir: str | Path,
    *,
    extra: int = 4000,
    threshold: float = THRESHOLD,
    epochs: int = EPOCHS,
    processes: int = 2,
    progress: bool = True,
    label: str = "ego",
) -> dict[str, Any]:
    """The shielded run folder of ``run_dir`` in ``out_dir``: its ``model.zip`` with a critic,
    the run's records (:data:`baselines.seeds.RUN_RECORDS`: its config, arguments and
    evaluation curve) and ``critic.json`` (the critic's scenes and figures)."""
    from baselines.run_folder import write_json

    run_dir = Path(run_dir)
    setup = run_setup(run_dir)
    seeds = critic_scenes(setup, extra)
    t0 = time.perf_counter()
    data = experience(run_dir, seeds, processes, progress=progress, label=label)
    t1 = time.perf_counter()
    unsafe = data["unsafe"]
    critic = fit_critic(
        data["obs"],
        unsafe,
        epochs=epochs,
        seed=setup["seed"],
        threshold=threshold,
        info={
            "scenes": len(seeds),
            "run": str(run_dir),
            "label": (
                "Q > 1 or a collision"
                if label == "ego"
                else "Q > 1, a collision or the other car's safety zone"
            )
            + ", against any of "
            + ", ".join(data["per_opponent"]),
        },
    )
    t2 = time.perf_counter()
    folder = Path(out_dir) / shielded_name(run_dir)
    attach(run_dir / "model.zip", critic, folder / "model.zip")
    from baselines.seeds import RUN_RECORDS

    for name in RUN_RECORDS:  # the DQN's records and curves: its training is the shielded model's
        if (run_dir / name).is_file():
            shutil.copyfile(run_dir / name, folder / name)
    record = {
        "run": str(run_dir),
        "model": str(folder / "model.zip"),
        "scenes": len(seeds),
        "pool_scenes": len(setup["pool"]),
        "extra_scenes": extra,
        "unsafe_share": float(unsafe.mean()),
        "unsafe_share_per_opponent": data["per_opponent"],
        "experience_s": round(t1 - t0, 1),
        "fit_s": round(t2 - t1, 1),
        "threshold": threshold,
        "label": label,
        "epochs": epochs,
        "seed": setup["seed"],
        "scene_seeds": seeds,
    }
    write_json(folder / CRITIC_RECORD, record)
    return record


def shield_series(manifest_path: str | Path, out_dir: str | Path, **kwargs: Any) -> Path:
    """:func:`shield_run` for every seed of a seeds manifest (:mod:`baselines.seeds`), and
    the shielded series' manifest in ``out_dir`` (the same chosen seed)."""
    from baselines.run_folder import write_json

    manifest = json.loads(Path(manifest_path).read_text())
    for entry in manifest["seeds"].values():
        record = shield_run(entry["run_dir"], out_dir, **kwargs)
        entry["run_dir"] = str(Path(record["model"]).parent)
        entry["critic"] = {k: v for k, v in record.items() if k != "scene_seeds"}
    manifest["name"] = f"{manifest['name']}_shielded"
    path = Path(out_dir) / f"{manifest['name']}_seeds.json"
    write_json(path, manifest)
    return path


def set_fallback(model_path: str | Path, fallback: str, out_path: str | Path) -> Path:
    """Write the shielded DQN of ``model_path`` with its critic's ``fallback`` set to
    ``fallback`` (:data:`agents.fallback.FALLBACKS`) to ``out_path`` (atomically); the
    critic's weights, threshold and penalty are kept.

    Raises:
        ValueError: the model has no safety critic, or an unknown fallback.
    """
    import dataclasses

    from stable_baselines3 import DQN

    critic = SafetyCritic.from_spec(
        getattr(DQN.load(model_path, device="cpu"), "safety_critic", None)
    )
    if critic is None:
        raise ValueError(f"{model_path} has no safety critic")
    return attach(model_path, dataclasses.replace(critic, fallback=fallback), out_path)


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument(
        "run", help="a one-shot DQN run folder against gtp, or a seeds manifest (*_seeds.json)"
    )
    p.add_argument("--out", required=True, help="folder of the shielded run folder(s)")
    p.add_argument("--extra-scenes", type=int, default=4000, help="new scenes (default 4000)")
    p.add_argument("--threshold", type=float, default=THRESHOLD)
    p.add_argument("--epochs", type=int, default=EPOCHS)
    p.add_argument(
        "--label",
        choices=LABELS,
        default="ego",
        help="unsafe for the ego (default) or for both cars",
    )
    p.add_argument("--processes", type=int, default=2)
    p.add_argument("--no-progress", action="store_true")
    p.add_argument(
        "--ship", default=None, help="with a manifest: copy the chosen seed to models/<SHIP>.zip"
    )
    p.add_argument("--models", default="models", help="where --ship copies (default models)")
    a = p.parse_args(argv)
    if a.ship and not a.run.endswith(".json"):
        p.error("--ship needs a seeds manifest (*_seeds.json), not a run folder")
    kwargs = {
        "extra": a.extra_scenes,
        "threshold": a.threshold,
        "epochs": a.epochs,
        "label": a.label,
        "processes": a.processes,
        "progress": not a.no_progress,
    }
    try:
        if a.run.endswith(".json"):
            path = shield_series(a.run, a.out, **kwargs)
            print(path)
            if a.ship:
                from baselines.seeds import ship

                manifest = json.loads(path.read_text())
                print(ship(manifest, a.ship, a.models, "gtp"))  # GTP-UDrive on the curves
                chosen = Path(manifest["seeds"][str(manifest["chosen_seed"])]["run_dir"])
                shutil.copyfile(chosen / CRITIC_RECORD, Path(a.models) / a.ship / CRITIC_RECORD)
        else:
            record = shield_run(a.run, a.out, **kwargs)
            print(json.dumps({k: v for k, v in record.items() if k != "scene_seeds"}, indent=1))
    except (ValueError, FileNotFoundError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
