#!/usr/bin/env bash
# Issue 18: the retrained shipped models, three training seeds each, one run at a time.
#
#   bash models/train_seeds.sh            # from the repository root
#
# Each configuration trains seeds 0, 1, 2 (python -m baselines.seeds: a seed whose run
# already finished is kept), ships the median seed's final model.zip by final
# evaluation into models/<name>.zip, its records, the seeds' manifest (seeds.json) and
# the learning curves of all seeds (curves.png) into models/<name>/, then evaluates
# every seed on held-out scenes (python -m baselines.heldout: tournament scenes of
# base seed 18, checked disjoint from the runs' scene pools and evaluation scenes)
# into models/<name>/heldout.json. CORE pins every process (default: core 0);
# ONLY=name1,name2 runs those series alone.
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
OUT=${OUT:-runs/h18}
CORE=${CORE:-0}
run() { taskset -c "$CORE" nice -n 5 "$PY" "$@"; }

series() {  # series <ship name> <series name> <opponent of the held-out games> <references> <train args...>
  # (HELDOUT_BASE, default 18: the base seed of the held-out scenes)
  local name=$1 runs=$2 opponent=$3 refs=$4; shift 4
  [[ -n "${ONLY:-}" && ",$ONLY," != *",$name,"* ]] && return 0
  echo "[$(date -u +%T)] $name: $*"
  local curve_ref="${refs%%,*}"  # a -Q line on the curves; self-play has no fixed opponent
  [[ " $* " == *" --opponent self "* ]] && curve_ref=""
  run -m baselines.seeds "$@" --seeds 0,1,2 --out "$OUT" --ship "$name" \
    ${curve_ref:+--reference-agent "$curve_ref"} --no-progress
  run -m baselines.heldout "$OUT/${runs}_seeds.json" --opponent "$opponent" --reference "$refs" \
    --episodes 100 --sets 2 --base-seed "${HELDOUT_BASE:-18}" --out "$OUT/heldout_$name"
  cp "$OUT/heldout_$name/heldout.json" "models/$name/heldout.json"
}

# its values (the Optuna study's, ppo.yml) were chosen on base seeds 18, 46 and 47: held out on 48
HELDOUT_BASE=48 series ppo_oneshot_vs_gtp ppo_oneshot_vs_gtp gtp gtp --algo ppo --env oneshot --opponent gtp
series ppo_oneshot_vs_nominal ppo_oneshot_vs_nominal nominal gtp,nominal \
  --algo ppo --env oneshot --opponent nominal
series dqn_oneshot_vs_nominal dqn_oneshot_discrete_vs_nominal nominal gtp,nominal \
  --algo dqn --env oneshot_discrete --opponent nominal
# its lattice was chosen on base seed 18's scenes (configs/baselines/dqn.yml): held out on 19
HELDOUT_BASE=19 series dqn_oneshot_vs_gtp dqn_oneshot_discrete_vs_gtp gtp gtp \
  --algo dqn --env oneshot_discrete --opponent gtp
# the capped log reward and GTP-UDrive's end point (configs/baselines/dqn_capped.yml), chosen
# on other scenes; base seeds 18 and 19 were looked at with the earlier lattices: held out on
# 20 (and, after, on 1,000 scenes of base seed 21: docs/rl.md). Its runs are named as the
# series above: give it its own OUT (ONLY=dqn_oneshot_vs_gtp_capped OUT=runs/h18k)
HELDOUT_BASE=20 series dqn_oneshot_vs_gtp_capped dqn_oneshot_discrete_vs_gtp gtp gtp \
  --algo dqn --env oneshot_discrete --opponent gtp --config configs/baselines/dqn_capped.yml
# one-shot SAC at about a 1M-step PPO seed's wall time (configs/baselines/sac.yml)
series sac_oneshot_vs_gtp sac_oneshot_vs_gtp gtp gtp --algo sac --env oneshot --opponent gtp
series sac_oneshot_vs_nominal sac_oneshot_vs_nominal nominal gtp,nominal \
  --algo sac --env oneshot --opponent nominal
series ppo_receding_vs_nominal ppo_receding_vs_nominal nominal gap_acceptance,nominal \
  --algo ppo --env receding --opponent nominal
series sac_receding_vs_nominal sac_receding_vs_nominal nominal gap_acceptance,nominal \
  --algo sac --env receding --opponent nominal
# receding against the equilibrium player (budget_ms 20 in training), held out against gtp
series ppo_receding_vs_gtp ppo_receding_vs_gtp gtp gtp,ppo --algo ppo --env receding --opponent gtp
series sac_receding_vs_gtp sac_receding_vs_gtp gtp gtp,ppo_gtp --algo sac --env receding --opponent gtp
# self-play (one policy drives both cars), held out as the ego against nominal
series ppo_oneshot_selfplay ppo_oneshot_vs_self nominal gtp,nominal \
  --algo ppo --env oneshot --opponent self
series ppo_receding_selfplay ppo_receding_vs_self nominal gap_acceptance,nominal \
  --algo ppo --env receding --opponent self
series sac_oneshot_selfplay sac_oneshot_vs_self nominal gtp,nominal \
  --algo sac --env oneshot --opponent self

# the population policy (issue 18 item 5): held out against each member of the mixture
name=ppo_oneshot_population
if [[ -z "${ONLY:-}" || ",$ONLY," == *",$name,"* ]]; then
echo "[$(date -u +%T)] $name"
run -m baselines.seeds --algo ppo --env oneshot --opponent mixture --seeds 0,1,2 --out "$OUT" \
  --ship "$name" --reference-agent gtp --no-progress
for opp in nominal gap_acceptance cautious aggressive gtp random; do
  run -m baselines.heldout "$OUT/ppo_oneshot_vs_mixture_seeds.json" --opponent "$opp" --reference gtp \
    --episodes 100 --sets 2 --out "$OUT/heldout_${name}_$opp"
  cp "$OUT/heldout_${name}_$opp/heldout.json" "models/$name/heldout_$opp.json"
done
fi

# the capped DQN against gtp with a learned safety critic (issue 18, third stage): a critic per
# seed of the series above (its OUT), stored in each seed's model; held out on base seed 20
name=dqn_oneshot_vs_gtp_shielded
if [[ -z "${ONLY:-}" || ",$ONLY," == *",$name,"* ]]; then
echo "[$(date -u +%T)] $name"
run -m baselines.safety_critic "$OUT/dqn_oneshot_discrete_vs_gtp_seeds.json" --extra-scenes 4000 \
  --out "$OUT" --ship "$name" --no-progress
run -m baselines.heldout "$OUT/dqn_oneshot_discrete_vs_gtp_shielded_seeds.json" --opponent gtp \
  --reference gtp --episodes 100 --sets 2 --base-seed 20 --out "$OUT/heldout_$name"
cp "$OUT/heldout_$name/heldout.json" "models/$name/heldout.json"
fi

# a population DQN that goes (issue 18 item 5): the capped DQN against the opponent mixture,
# shielded by a critic of every member's unsafe rows (for both cars); held out against each member
name=dqn_oneshot_population_shielded
if [[ -z "${ONLY:-}" || ",$ONLY," == *",$name,"* ]]; then
echo "[$(date -u +%T)] $name"
run -m baselines.seeds --algo dqn --env oneshot_discrete --opponent mixture --seeds 0,1,2 \
  --config configs/baselines/dqn_capped.yml --out "$OUT" --reference-agent gtp --no-progress
run -m baselines.safety_critic "$OUT/dqn_oneshot_discrete_vs_mixture_seeds.json" --extra-scenes 0 --label both \
  --out "$OUT" --ship "$name" --no-progress
for opp in nominal gap_acceptance cautious aggressive gtp random; do
  run -m baselines.heldout "$OUT/dqn_oneshot_discrete_vs_mixture_shielded_seeds.json" --opponent "$opp" \
    --reference gtp --episodes 100 --sets 2 --out "$OUT/heldout_${name}_$opp"
  cp "$OUT/heldout_${name}_$opp/heldout.json" "models/$name/heldout_$opp.json"
done
fi
