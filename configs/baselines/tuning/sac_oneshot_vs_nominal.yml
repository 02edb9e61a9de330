study: sac_oneshot_vs_nominal
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 6
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/sac.yml
best_trial: 0
best_value: -0.30005
best_params:
  learning_rate: 0.001
  batch_size: 256
  tau: 0.01
  gradient_steps: 1
  learning_starts: 500
  width: 64
shipped:
  trial: 0
  value: -0.30005
chosen:
  learning_rate: 0.001
  batch_size: 256
  tau: 0.01
  gradient_steps: 1
  learning_starts: 500
  policy_kwargs:
    net_arch:
    - 64
    - 64
