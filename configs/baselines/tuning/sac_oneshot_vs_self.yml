study: sac_oneshot_vs_self
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 10
timesteps_per_trial: 30000
train_seed: 0
base_config: configs/baselines/sac.yml
best_trial: 5
best_value: -0.30044
best_params:
  learning_rate: 0.0012716333051697756
  batch_size: 256
  tau: 0.02
  gradient_steps: 2
  learning_starts: 500
  width: 64
shipped:
  trial: 0
  value: -0.31261
chosen:
  learning_rate: 0.0012716333051697756
  batch_size: 256
  tau: 0.02
  gradient_steps: 2
  learning_starts: 500
  policy_kwargs:
    net_arch:
    - 64
    - 64
