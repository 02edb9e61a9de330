study: sac_oneshot_vs_self
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 2
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/sac.yml
best_trial: 1
best_value: -0.30714
best_params:
  learning_rate: 0.0006466422717414558
  batch_size: 64
  tau: 0.05
  gradient_steps: 2
  learning_starts: 5000
  width: 128
shipped:
  trial: 0
  value: -0.31261
chosen:
  learning_rate: 0.0006466422717414558
  batch_size: 64
  tau: 0.05
  gradient_steps: 2
  learning_starts: 5000
  policy_kwargs:
    net_arch:
    - 128
    - 128
