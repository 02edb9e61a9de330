study: ppo_oneshot_vs_mixture
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 12
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 9
best_value: -0.29847
best_params:
  n_steps: 128
  batch_size: 64
  learning_rate: 0.0022608217805852554
  n_epochs: 3
  clip_range: 0.3
  width: 64
  log_std_shift: -0.5818419222118169
shipped:
  trial: 0
  value: -0.29852
chosen:
  learning_rate: 0.0022608217805852554
  n_steps: 128
  batch_size: 64
  n_epochs: 3
  clip_range: 0.3
  policy_kwargs:
    net_arch:
    - 64
    - 64
  log_std_init_per_dim:
  - -3.5818
  - -3.5818
  - -2.5818
  - -2.5818
  - -1.5818
  - -1.5818
