study: ppo_receding_vs_gtp
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 8
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 7
best_value: -0.41266
best_params:
  n_steps: 256
  batch_size: 64
  learning_rate: 0.00014797436725351464
  n_epochs: 10
  clip_range: 0.2
  width: 256
  log_std_shift: -0.34916733294923874
shipped:
  trial: 0
  value: -0.41266
chosen:
  learning_rate: 0.00014797436725351464
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 256
    - 256
  log_std_init_per_dim:
  - -3.3492
  - -3.3492
  - -2.3492
  - -2.3492
  - -1.3492
  - -1.3492
