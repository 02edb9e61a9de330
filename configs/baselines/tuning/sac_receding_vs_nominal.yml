study: sac_receding_vs_nominal
library: optuna 5.1.0
sampler: TPESampler
direction: maximize
objective: mean -Q of the last 3 evaluations (the run's evaluation scenes, seeds 1000000007-,
  the tuning scenes)
trials_complete: 10
timesteps_per_trial: 50000
train_seed: 0
base_config: configs/baselines/sac.yml
best_trial: 5
best_value: -0.41266
best_params:
  learning_rate: 0.00015597561577330622
  batch_size: 64
  tau: 0.02
  gradient_steps: 1
  learning_starts: 500
  width: 128
shipped:
  trial: 0
  value: -0.42981
chosen:
  learning_rate: 0.00015597561577330622
  batch_size: 64
  tau: 0.02
  gradient_steps: 1
  learning_starts: 500
  policy_kwargs:
    net_arch:
    - 128
    - 128
