#!/usr/bin/env bash
# Train every shipped model with the repository's own training script and copy it here.
#
#   bash models/train_all.sh            # from the repository root; ~40 min on 2 cores
#
# Two lanes run side by side, one core each (one torch thread; the configs' vec_env:
# DummyVecEnv when the shipped models were trained, FlatVecEnv since, the same
# transitions). Each run
# folder is runs/shipped/<run>/ (see baselines/train.py). models/<name>.zip is the
# run's best_model.zip (self-play runs: model.zip), and models/<name>/ keeps its
# config.yml, args.yml, command.txt, summary.json (wall time, steps/s) and evaluation
# curve. `python -m gtp_udrive train` is `gtp-udrive train`. Seed 0 everywhere.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${OUT:-runs/shipped}
mkdir -p "$OUT/logs"

train() {  # train <ship name> <args...>
  local name=$1; shift
  local log="$OUT/logs/$name.log"
  echo "[$(date +%T)] start $name: $*"
  "$PY" -m gtp_udrive train --out "$OUT" --seed 0 "$@" > "$log" 2>&1
  local run
  run=$(tail -n 1 "$log" | cut -d' ' -f1)
  # fixed opponent: the best evaluated checkpoint (EvalCallback's best_model.zip, 20 fixed
  # scenes); self-play: the final model (its evaluation plays the ego role only)
  case $name in
    *selfplay) cp "$run/model.zip" "models/$name.zip" ;;
    *) cp "$run/best_model.zip" "models/$name.zip" ;;
  esac
  mkdir -p "models/$name"
  cp "$run"/{config.yml,args.yml,command.txt,summary.json,evaluations.npz,evaluations.png} "models/$name/"
  echo "[$(date +%T)] done  $name: $(tail -n 1 "$log")"
}

lane_a() {
  train ppo_oneshot_vs_nominal  --algo ppo --env oneshot  --opponent nominal
  train ppo_oneshot_vs_gtp      --algo ppo --env oneshot  --opponent gtp
  train ppo_receding_vs_nominal --algo ppo --env receding --opponent nominal
  train ppo_receding_vs_gtp     --algo ppo --env receding --opponent gtp
  train ppo_oneshot_selfplay    --algo ppo --env oneshot  --opponent self
  train ppo_receding_selfplay   --algo ppo --env receding --opponent self
  train dqn_oneshot_vs_nominal  --algo dqn --env oneshot_discrete --opponent nominal
}

lane_b() {
  train sac_oneshot_vs_nominal  --algo sac --env oneshot  --opponent nominal
  train sac_receding_vs_nominal --algo sac --env receding --opponent nominal
  train sac_receding_vs_gtp     --algo sac --env receding --opponent gtp
  # reuses the GTP decisions lane A pre-solved for ppo_oneshot_vs_gtp (same seed, same scenes)
  until ls "$OUT"/.cache/gtp_one_shot_*.json > /dev/null 2>&1; do sleep 10; done
  train sac_oneshot_vs_gtp      --algo sac --env oneshot  --opponent gtp
  train sac_oneshot_selfplay    --algo sac --env oneshot  --opponent self
}

start=$(date +%s)
lane_a & pa=$!
lane_b & pb=$!
wait $pa $pb
echo "all shipped models trained in $(( $(date +%s) - start )) s"
