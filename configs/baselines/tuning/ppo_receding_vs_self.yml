study: ppo_receding_vs_self
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 8
timesteps_per_trial: 400000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 5
best_value: -0.22821
best_params:
  n_steps: 256
  batch_size: 64
  learning_rate: 0.0007476676879422073
  n_epochs: 10
  clip_range: 0.2
  width: 64
  log_std_shift: 0.8142411807286043
shipped:
  trial: 0
  value: -0.25304
chosen:
  learning_rate: lin_0.0007476676879422073
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
  log_std_init_per_dim:
  - -2.1858
  - -2.1858
  - -2.1858
  - -2.1858
  - -2.1858
  - -2.1858
