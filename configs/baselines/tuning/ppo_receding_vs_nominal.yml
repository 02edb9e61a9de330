study: ppo_receding_vs_nominal
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 20
timesteps_per_trial: 100000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 12
best_value: -0.34007
best_params:
  n_steps: 128
  batch_size: 64
  learning_rate: 0.001453612369240512
  n_epochs: 3
  clip_range: 0.3
  width: 64
  log_std_shift: -0.40516314554085525
shipped:
  trial: 0
  value: -0.40153
chosen:
  learning_rate: 0.001453612369240512
  n_steps: 128
  batch_size: 64
  n_epochs: 3
  clip_range: 0.3
  policy_kwargs:
    net_arch:
    - 64
    - 64
  log_std_init_per_dim:
  - -3.4052
  - -3.4052
  - -2.4052
  - -2.4052
  - -1.4052
  - -1.4052
