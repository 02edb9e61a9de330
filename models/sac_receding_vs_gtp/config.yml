gtp_env/UnprotectedLeftTurn-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  n_timesteps: 200000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 10000
  n_eval_episodes: 20
  save_freq: 5000
  learning_rate: 0.001
  buffer_size: 100000
  learning_starts: 500
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  tau: 0.01
  ent_coef: auto
  opponent_kwargs:
    budget_ms: 20
