# PPO receding against nominal with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/ppo_receding_vs_nominal.yml, best of 20 trials of 100k steps on
# the tuning scenes). Everything else is ppo.yml's entry for this opponent (extends, layered).
#   python -m baselines.seeds --algo ppo --env receding --opponent nominal --seeds 0,1,2 \
#       --config configs/baselines/ppo_receding_tuned.yml --out runs/h18rt
extends: ppo.yml

gtp_env/UnprotectedLeftTurn-v0:
  opponents:
    nominal:
      # the study's chosen values
      learning_rate: 1.453612369240512e-3
      n_steps: 128
      batch_size: 64
      n_epochs: 3
      clip_range: 0.3
      policy_kwargs: {net_arch: [64, 64]}
      log_std_init_per_dim: [-3.4052, -3.4052, -2.4052, -2.4052, -1.4052, -1.4052]
