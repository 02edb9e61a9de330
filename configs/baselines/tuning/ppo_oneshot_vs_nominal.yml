study: ppo_oneshot_vs_nominal
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 16
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/ppo.yml
best_trial: 14
best_value: -0.28859
best_params:
  n_steps: 64
  batch_size: 64
  learning_rate: 0.0010473677435397265
  n_epochs: 10
  clip_range: 0.2
  width: 64
  log_std_shift: -0.1788715215978631
shipped:
  trial: 0
  value: -0.29248
chosen:
  learning_rate: 0.0010473677435397265
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  clip_range: 0.2
  policy_kwargs:
    net_arch:
    - 64
    - 64
  log_std_init_per_dim:
  - -3.1789
  - -3.1789
  - -2.1789
  - -2.1789
  - -1.1789
  - -1.1789
