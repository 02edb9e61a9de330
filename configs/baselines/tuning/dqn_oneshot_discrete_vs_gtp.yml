study: dqn_oneshot_discrete_vs_gtp
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 16
timesteps_per_trial: 50000
train_seed: 0
base_config: configs/baselines/dqn.yml
best_trial: 14
best_value: -0.24913
best_params:
  learning_rate: 0.00036337585625607937
  batch_size: 64
  train_freq: 1
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  width: 128
shipped:
  trial: 0
  value: -0.28089
chosen:
  learning_rate: 0.00036337585625607937
  batch_size: 64
  train_freq: 1
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.02
  policy_kwargs:
    net_arch:
    - 128
    - 128
