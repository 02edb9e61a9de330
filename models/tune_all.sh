#!/usr/bin/env bash
# Issue 18 item 2: the Optuna studies of the one-shot configurations against gtp, one per
# algorithm, and of the receding ones against nominal (python -m baselines.tune: each trial
# a real training run, the first one the shipped entry's own values; records in
# configs/baselines/tuning/). A study resumes from its <out>/study.db with the same command.
# The PPO one-shot study's values are now ppo.yml's entry (shipped 2026-12-25): a new study
# of it starts from them.
#
#   bash models/tune_all.sh               # from the repository root
#
# CORE pins every process (default: core 0); ONLY=ppo,sac,dqn runs those studies alone.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${OUT:-runs}
CORE=${CORE:-0}
study() {  # study <algo> <tune args...>
  local algo=$1; shift
  [[ -n "${ONLY:-}" && ",$ONLY," != *",$algo,"* ]] && return 0
  echo "[$(date -u +%T)] $algo: $*"
  taskset -c "$CORE" nice -n 5 "$PY" -m baselines.tune --algo "$algo" "$@"
}

# 2026-12-18 (the PPO study began before the shipped values were enqueued as a first trial)
study ppo --env oneshot --opponent gtp --trials 12 --timesteps 30000 --out "$OUT/h18/tune"
# 2026-12-25
study sac --env oneshot --opponent gtp --trials 12 --timesteps 30000 --out "$OUT/tune_sac"
study dqn --env oneshot_discrete --opponent gtp --trials 16 --timesteps 50000 --out "$OUT/tune_dqn"
# 2026-12-25, fifth session: the receding configurations against nominal
study ppo --env receding --opponent nominal --trials 20 --timesteps 100000 --out "$OUT/tune_ppo_rec"
study sac --env receding --opponent nominal --trials 10 --timesteps 50000 --out "$OUT/tune_sac_rec"
# 2026-12-25, fifth session: the one-shot configurations against nominal
study ppo --env oneshot --opponent nominal --trials 16 --timesteps 30000 --out "$OUT/tune_ppo_nom"
study dqn --env oneshot_discrete --opponent nominal --trials 12 --timesteps 50000 --out "$OUT/tune_dqn_nom"
# 2026-12-25, sixth session: the self-play configurations, SAC one-shot against nominal and
# the PPO population policy (each trial's budget holds at least three evaluations)
# (a first study of 12 x 30k steps, in the git history of its records, ended before the
# shipped curve leaves its first plateau at 40-50k steps)
study ppo --env oneshot --opponent self --trials 12 --timesteps 100000 --out "$OUT/tune_ppo_self100"
# (a first study of 10 x 150k steps, in the git history of its records: at 150k the shipped
# series still has penalized crossings, which it leaves by 300k)
study ppo --env receding --opponent self --trials 8 --timesteps 400000 --out "$OUT/tune_ppo_rec_self400"
study sac --env oneshot --opponent nominal --trials 6 --timesteps 30000 --out "$OUT/tune_sac_nom"
study sac --env oneshot --opponent self --trials 10 --timesteps 30000 --out "$OUT/tune_sac_self"
study ppo --env oneshot --opponent mixture --trials 12 --timesteps 30000 --out "$OUT/tune_ppo_mix"
# 2026-12-25, sixth session: PPO receding against gtp (3-9 min a trial on one core, the gtp
# opponent at its 20 ms budget)
study ppo --env receding --opponent gtp --trials 8 --timesteps 30000 --out "$OUT/tune_ppo_rec_gtp"
