study: ppo_oneshot_vs_self
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 12
timesteps_per_trial: 100000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 7
best_value: -0.25052
best_params:
  n_steps: 64
  batch_size: 64
  learning_rate: 0.0007142262922575788
  n_epochs: 10
  clip_range: 0.3
  width: 128
  log_std_shift: 0.0708721184026351
shipped:
  trial: 0
  value: -0.25135
chosen:
  learning_rate: 0.0007142262922575788
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  clip_range: 0.3
  policy_kwargs:
    net_arch:
    - 128
    - 128
  log_std_init_per_dim:
  - -2.9291
  - -2.9291
  - -1.9291
  - -1.9291
  - -0.9291
  - -0.9291
