# PPO receding self-play with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/ppo_receding_vs_self.yml, best of 8 trials of 400k steps on the
# tuning scenes: -0.2282 against the shipped values' -0.2530). It changes the start of the
# decayed learning rate (7.5e-4, not 5e-4) and raises the initial log std by 0.81; everything
# else is ppo.yml's self-play entry (extends, layered). Not yet trained at the full budget:
#   python -m baselines.seeds --algo ppo --env receding --opponent self --seeds 0,1,2 \
#       --config configs/baselines/ppo_receding_selfplay_tuned.yml --out runs/h18rs
extends: ppo.yml

gtp_env/UnprotectedLeftTurn-v0:
  opponents:
    self:
      # the study's chosen values (trial 5)
      learning_rate: lin_0.0007476676879422073
      log_std_init_per_dim: [-2.1858, -2.1858, -2.1858, -2.1858, -2.1858, -2.1858]
