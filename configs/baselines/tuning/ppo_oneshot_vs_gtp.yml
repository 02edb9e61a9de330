study: ppo_oneshot_vs_gtp
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 12
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 8
best_value: -0.27909
best_params:
  n_steps: 128
  batch_size: 64
  learning_rate: 0.0009943866680706798
  n_epochs: 5
  clip_range: 0.3
  width: 128
  log_std_shift: -0.3507266379043201
chosen:
  learning_rate: 0.0009943866680706798
  n_steps: 128
  batch_size: 64
  n_epochs: 5
  clip_range: 0.3
  policy_kwargs:
    net_arch:
    - 128
    - 128
  log_std_init_per_dim:
  - -3.3507
  - -3.3507
  - -2.3507
  - -2.3507
  - -1.3507
  - -1.3507
