study: ppo_receding_vs_self
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 10
timesteps_per_trial: 150000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 4
best_value: -0.41266
best_params:
  n_steps: 128
  batch_size: 128
  learning_rate: 0.0017288058885750873
  n_epochs: 20
  clip_range: 0.2
  width: 256
  log_std_shift: -0.7625445620915119
shipped:
  trial: 0
  value: -106.19388
chosen:
  learning_rate: lin_0.0017288058885750873
  n_steps: 128
  batch_size: 128
  n_epochs: 20
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 256
    - 256
  log_std_init_per_dim:
  - -3.7625
  - -3.7625
  - -3.7625
  - -3.7625
  - -3.7625
  - -3.7625
