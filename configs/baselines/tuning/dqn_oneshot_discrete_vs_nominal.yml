study: dqn_oneshot_discrete_vs_nominal
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 12
timesteps_per_trial: 50000
train_seed: 0
base_config: configs/baselines/dqn.yml
best_trial: 3
best_value: -0.25045
best_params:
  learning_rate: 0.0009658179826892162
  batch_size: 32
  train_freq: 4
  target_update_interval: 250
  exploration_fraction: 0.1
  exploration_final_eps: 0.1
  width: 256
shipped:
  trial: 0
  value: -0.26642
chosen:
  learning_rate: 0.0009658179826892162
  batch_size: 32
  train_freq: 4
  target_update_interval: 250
  exploration_fraction: 0.1
  exploration_final_eps: 0.1
  policy_kwargs:
    net_arch:
    - 256
    - 256
