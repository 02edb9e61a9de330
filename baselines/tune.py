"""Hyper-parameter studies with Optuna: short training runs, the study recorded next to the configs.

::

    python -m baselines.tune --algo ppo --env oneshot --opponent gtp --trials 20 \\
        --timesteps 50000 --out runs/tune

Why not rl-zoo3's ``--optimize``: its trainer builds environments from a
Gymnasium id and ``env_kwargs`` alone, while a run here also needs the
opponent, the pre-solved scene pool of ``gtp``, the reward transform and the
evaluation on fixed scenes (:func:`baselines.train.train`); wrapping all that as
rl-zoo3 env ids would mean a second trainer. So each Optuna trial is one
:func:`baselines.train.train` run (the same code as a shipped model's) with the
trial's values merged over the shipped entry of ``configs/baselines/<algo>.yml``.

- Sampler: TPE (``optuna.samplers.TPESampler``, seeded by ``--sampler-seed``),
  the first ``--startup`` trials random; no pruner (a trial is one short run).
- Search space: :data:`SEARCH_SPACES` (PPO: learning rate, rollout length, minibatch,
  epochs, clip range, the width of the MLP, a shift of the initial log std; SAC: learning
  rate, minibatch, ``tau``, gradient steps, warm-up steps, width; DQN: learning rate,
  minibatch, training frequency, target update interval, exploration schedule, width).
- First trial: the shipped entry's own values (:func:`shipped_params`), so the records
  say what the shipped settings score under the same budget (``shipped``).
- Objective (maximised): the mean ``-Q`` of the run's last three evaluations on its
  evaluation scenes (seeds from :data:`baselines.train.EVAL_SEED0`, **the tuning
  scenes**); every trial trains with seed ``--train-seed`` (the scene pool of
  ``gtp`` is then the same and pre-solved once). Figures reported for a tuned
  model are measured on other scenes (``models/README.md``).
- Storage: ``<out>/study.db`` (SQLite): an interrupted study resumes with the same
  command (``--trials`` is the total).
- Records: ``configs/baselines/tuning/<algo>_<env>_vs_<opponent>.yml`` (the study's
  settings, the best trial, the chosen values as a config entry) and
  ``..._trials.csv`` (every trial: values, objective, wall time, run folder), both
  rewritten after each trial, atomically.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from baselines.hyperparams import load_hyperparams
from baselines.run_folder import write_yaml
from baselines.seeds import series_name
from gtp_env.io import atomic_path

TUNING_DIR = Path(__file__).resolve().parents[1] / "configs" / "baselines" / "tuning"
"""Where the studies' records go in the repository (``configs/baselines/tuning/``)."""


def _learning_rate(trial: Any, base: dict[str, Any]) -> float | str:
    """The learning rate, in the shipped entry's form: a constant, or (when the entry
    decays it, ``lin_<value>``, :func:`baselines.hyperparams.with_schedules`) the start of
    the same linear decay."""
    rate = trial.suggest_float("learning_rate", 1e-4, 3e-3, log=True)
    return f"lin_{rate!r}" if _is_schedule(base.get("learning_rate")) else rate


def _is_schedule(value: Any) -> bool:
    return isinstance(value, str) and value.startswith("lin_")


def _ppo_space(trial: Any, base: dict[str, Any]) -> dict[str, Any]:
    """PPO: learning rate, rollout length, minibatch, epochs, clip range, MLP width and a
    shift of the initial log std."""
    n_steps = trial.suggest_categorical("n_steps", [32, 64, 128, 256])
    n_envs = int(base.get("n_envs", 2))
    batch = trial.suggest_categorical("batch_size", [32, 64, 128, 256])
    out = {
        "learning_rate": _learning_rate(trial, base),
        "n_steps": n_steps,
        # a minibatch no larger than a rollout (SB3 truncates otherwise)
        "batch_size": min(batch, n_steps * n_envs),
        "n_epochs": trial.suggest_categorical("n_epochs", [3, 5, 10, 20]),
        "clip_range": trial.suggest_categorical("clip_range", [0.1, 0.2, 0.3]),
        "policy_kwargs": {
            "net_arch": [trial.suggest_categorical("width", [64, 128, 256])] * 2,
        },
    }
    shift = trial.suggest_float("log_std_shift", -1.0, 1.0)
    if base.get("log_std_init_per_dim") is not None:
        out["log_std_init_per_dim"] = [round(v + shift, 4) for v in base["log_std_init_per_dim"]]
    return out


def _sac_space(trial: Any, base: dict[str, Any]) -> dict[str, Any]:
    """SAC: learning rate, minibatch, target smoothing ``tau``, gradient steps per env
    step, warm-up steps and MLP width (the entropy coefficient stays ``auto``)."""
    return {
        "learning_rate": _learning_rate(trial, base),
        "batch_size": trial.suggest_categorical("batch_size", [64, 128, 256, 512]),
        "tau": trial.suggest_categorical("tau", [0.005, 0.01, 0.02, 0.05]),
        "gradient_steps": trial.suggest_categorical("gradient_steps", [1, 2]),
        "learning_starts": trial.suggest_categorical("learning_starts", [500, 2000, 5000]),
        "policy_kwargs": {
            "net_arch": [trial.suggest_categorical("width", [64, 128, 256])] * 2,
        },
    }


def _dqn_space(trial: Any, base: dict[str, Any]) -> dict[str, Any]:
    """DQN: learning rate, minibatch, training frequency, target update interval, the
    exploration schedule and MLP width."""
    return {
        "learning_rate": _learning_rate(trial, base),
        "batch_size": trial.suggest_categorical("batch_size", [32, 64, 128, 256]),
        "train_freq": trial.suggest_categorical("train_freq", [1, 4, 8]),
        "target_update_interval": trial.suggest_categorical(
            "target_update_interval", [250, 500, 1000, 5000]
        ),
        "exploration_fraction": trial.suggest_categorical("exploration_fraction", [0.1, 0.3, 0.5]),
        "exploration_final_eps": trial.suggest_categorical(
            "exploration_final_eps", [0.01, 0.02, 0.05, 0.1]
        ),
        "policy_kwargs": {
            "net_arch": [trial.suggest_categorical("width", [64, 128, 256])] * 2,
        },
    }


SEARCH_SPACES = {"ppo": _ppo_space, "sac": _sac_space, "dqn": _dqn_space}
"""Each algorithm's search space: ``(trial, shipped entry) -> config keys``."""


def shipped_params(algo: str, base: dict[str, Any]) -> dict[str, Any] | None:
    """The shipped entry ``base`` as the search space's parameters (Optuna's names), so a
    study's first trial scores the shipped values under the trials' own budget; None when
    the entry leaves one of them to the library's default or sets one outside the space."""
    space = _SpaceProbe()
    search_space(algo)(space, base)
    out = {}
    for name in space.names():
        if name == "width":
            value = (base.get("policy_kwargs") or {}).get("net_arch", [64])[0]
        elif name == "log_std_shift":  # PPO's shift of the shipped log std: none
            value = 0.0
        elif name == "learning_rate" and _is_schedule(base.get(name)):
            try:  # a decayed rate: its start (the trial's form, _learning_rate)
                value = float(base[name][len("lin_") :])
            except ValueError:
                return None
        elif name in base:
            value = base[name]
        else:
            return None
        if not space.holds(name, value):
            return None
        out[name] = value
    return out


class _SpaceProbe:
    """A stand-in for an ``optuna.Trial`` that records a search space's parameters (each
    categorical's choices, each float's range) as the space function asks for them."""

    def __init__(self) -> None:
        self.choices: dict[str, list] = {}
        self.ranges: dict[str, tuple[float, float]] = {}

    def suggest_categorical(self, name: str, choices: list) -> Any:
        self.choices[name] = list(choices)
        return choices[0]

    def suggest_float(self, name: str, low: float, high: float, log: bool = False) -> float:
        self.ranges[name] = (low, high)
        return low

    def names(self) -> list[str]:
        """The parameters: the categoricals, then the floats."""
        return [*self.choices, *self.ranges]

    def holds(self, name: str, value: Any) -> bool:
        """Whether ``value`` is one the space can give ``name``."""
        if name in self.choices:
            return value in self.choices[name]
        low, high = self.ranges[name]
        return isinstance(value, int | float) and low <= value <= high


def suggest(trial: Any, algo: str, base: dict[str, Any]) -> dict[str, Any]:
    """The trial's hyper-parameters (config keys), sampled from ``algo``'s search space
    (:data:`SEARCH_SPACES`).

    Args:
        trial: an ``optuna.Trial``.
        algo: ``"ppo"``, ``"sac"`` or ``"dqn"``.
        base: the shipped entry (PPO's ``log_std_init_per_dim`` is shifted, not replaced).

    Raises:
        ValueError: an algorithm without a search space.
    """
    return search_space(algo)(trial, base)


def search_space(algo: str) -> Any:
    """``algo``'s search space function (:data:`SEARCH_SPACES`).

    Raises:
        ValueError: an algorithm without a search space.
    """
    space = SEARCH_SPACES.get(algo)
    if space is None:
        raise ValueError(
            f"no search space for algo {algo!r}; expected one of {sorted(SEARCH_SPACES)}"
        )
    return space


def objective_value(run_dir: Path, last: int = 3) -> float:
    """Mean ``-Q`` of a run's last ``last`` evaluations (``evaluations.npz``).

    Raises:
        ValueError: the run ended before its first evaluation (:func:`run_study` refuses
            trials shorter than ``eval_freq``, so here it was cut short).
    """
    path = Path(run_dir) / "evaluations.npz"
    if not path.is_file():
        raise ValueError(
            f"{run_dir}: no evaluations.npz, the run ended before its first evaluation"
        )
    ev = np.load(path)
    return float(ev["results"].mean(axis=1)[-last:].mean())


def run_study(
    algo: str,
    env_id: str,
    opponent: str,
    trials: int,
    timesteps: int,
    out_dir: str | Path,
    *,
    train_seed: int = 0,
    sampler_seed: int = 0,
    startup: int = 5,
    config: str | Path | None = None,
    records_dir: str | Path = TUNING_DIR,
    progress: bool = False,
) -> Any:
    """Run (or resume) the study up to ``trials`` trials; returns the ``optuna.Study``.

    Args:
        algo, env_id, opponent: the configuration tuned (as :func:`baselines.train.train`).
        trials: total trials of the study (those already in ``<out>/study.db`` count).
        timesteps: environment steps per trial.
        out_dir: the study's folder (``study.db``, one run folder per trial).
        train_seed: the training seed of every trial.
        sampler_seed: seed of the TPE sampler.
        startup: random trials before TPE starts modelling.
        config: the base hyper-parameter file (None: the shipped one).
        records_dir: where the ``.yml`` and ``_trials.csv`` records go.
        progress: progress bars of the trials' runs.
    """
    import optuna

    from baselines.train import train

    if trials < 1 or timesteps < 1:
        raise ValueError(f"--trials and --timesteps must be >= 1, got {trials} and {timesteps}")
    base = load_hyperparams(algo, _env_id(env_id), opponent, config)
    eval_freq = base.get("eval_freq")
    if isinstance(eval_freq, int | float) and timesteps < eval_freq:
        raise ValueError(
            f"--timesteps {timesteps}: a trial must run at least the config's eval_freq"
            f" ({eval_freq} steps) to be scored by its evaluations"
        )
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)  # after the checks: a refused study leaves nothing
    name = series_name(algo, env_id, opponent)
    study = optuna.create_study(
        study_name=name,
        storage=f"sqlite:///{out / 'study.db'}",
        load_if_exists=True,
        direction="maximize",
        sampler=optuna.samplers.TPESampler(seed=sampler_seed, n_startup_trials=startup),
    )

    shipped = shipped_params(algo, base)
    if not study.trials and shipped is not None:  # a new study: first the shipped values
        study.enqueue_trial(shipped)

    def objective(trial: Any) -> float:
        values = suggest(trial, algo, base)
        entry = copy.deepcopy(base)
        entry.update(values)
        t0 = time.perf_counter()
        run = train(
            algo,
            env_id,
            opponent,
            timesteps=timesteps,
            seed=train_seed,
            out_dir=out,
            config={_env_id(env_id): entry},
            progress=progress,
        )
        trial.set_user_attr("run_dir", str(run))
        trial.set_user_attr("wall_s", round(time.perf_counter() - t0, 1))
        return objective_value(run)

    def record(study: Any, _trial: Any) -> None:
        write_records(
            study, algo, env_id, opponent, timesteps, base, records_dir, train_seed, config
        )
        best = study.best_trial
        print(
            f"trial {_trial.number}: {_trial.value:.4f} (best {best.number}: {best.value:.4f})",
            flush=True,
        )

    done = len([t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE])
    if done < trials:
        study.optimize(objective, n_trials=trials - done, callbacks=[record])
    else:
        write_records(
            study, algo, env_id, opponent, timesteps, base, records_dir, train_seed, config
        )
    return study


def _env_id(env_id: str) -> str:
    from baselines.envs import resolve_env_id

    return resolve_env_id(env_id)


def chosen_entry(study: Any, algo: str, base: dict[str, Any]) -> dict[str, Any]:
    """The best trial's values as config keys (what a tuned entry sets)."""
    import optuna

    fixed = optuna.trial.FixedTrial(study.best_trial.params)
    return suggest(fixed, algo, base)


def write_records(
    study: Any,
    algo: str,
    env_id: str,
    opponent: str,
    timesteps: int,
    base: dict[str, Any],
    records_dir: str | Path,
    train_seed: int,
    config: str | Path | None = None,
) -> tuple[Path, Path]:
    """``<name>.yml`` (settings, best trial, chosen values) and ``<name>_trials.csv``."""
    import optuna

    records = Path(records_dir)
    name = series_name(algo, env_id, opponent)
    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    best = study.best_trial
    doc = {
        "study": name,
        "library": f"optuna {optuna.__version__}",
        "sampler": type(study.sampler).__name__,
        "direction": "maximize",
        "objective": (
            "mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds "
            "1000000007-, the tuning scenes)"
        ),
        "trials_complete": len(complete),
        "timesteps_per_trial": timesteps,
        "train_seed": train_seed,
        "base_config": str(config) if config else f"configs/baselines/{algo}.yml",
        "best_trial": best.number,
        "best_value": round(float(best.value), 5),
        "best_params": best.params,
        "shipped": _shipped_record(study, algo, base),
        "chosen": chosen_entry(study, algo, base),
    }
    yml = records / f"{name}.yml"
    csv = records / f"{name}_trials.csv"
    write_yaml(yml, doc)
    df = study.trials_dataframe(attrs=("number", "value", "params", "user_attrs", "state"))
    with atomic_path(csv) as tmp:
        df.to_csv(tmp, index=False)
    return yml, csv


def _shipped_record(study: Any, algo: str, base: dict[str, Any]) -> dict[str, Any] | None:
    """The first trial whose parameters are the shipped entry's, and its objective (None:
    no such trial, e.g. a study begun before the shipped values were enqueued)."""
    import optuna

    params = shipped_params(algo, base)
    if params is None:
        return None
    for t in study.trials:
        if t.state == optuna.trial.TrialState.COMPLETE and t.params == params:
            return {"trial": t.number, "value": round(float(t.value), 5)}
    return None


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m baselines.tune", description=__doc__.split("\n")[0])
    p.add_argument("--algo", default="ppo")
    p.add_argument("--env", dest="env_id", default="oneshot")
    p.add_argument("--opponent", default="gtp")
    p.add_argument("--trials", type=int, default=20, help="total trials of the study")
    p.add_argument("--timesteps", type=int, default=50_000, help="steps per trial")
    p.add_argument("--out", dest="out_dir", default="runs/tune", help="the study's folder")
    p.add_argument("--train-seed", type=int, default=0)
    p.add_argument("--sampler-seed", type=int, default=0)
    p.add_argument("--startup", type=int, default=5, help="random trials before TPE")
    p.add_argument("--config", default=None, help="base hyper-parameter file")
    p.add_argument("--records", default=str(TUNING_DIR), help="folder of the study's records")
    return p


def main(argv: list[str] | None = None) -> int:
    a = build_parser().parse_args(argv)
    try:
        study = run_study(
            a.algo,
            a.env_id,
            a.opponent,
            a.trials,
            a.timesteps,
            a.out_dir,
            train_seed=a.train_seed,
            sampler_seed=a.sampler_seed,
            startup=a.startup,
            config=a.config,
            records_dir=a.records,
        )
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"best trial {study.best_trial.number}: {study.best_value:.4f} {study.best_params}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
