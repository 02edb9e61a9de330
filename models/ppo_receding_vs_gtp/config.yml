gtp_env/UnprotectedLeftTurn-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  log_std_init_per_dim:
  - -3.0
  - -3.0
  - -2.0
  - -2.0
  - -1.0
  - -1.0
  n_timesteps: 400000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 10000
  n_eval_episodes: 20
  save_freq: 10000
  learning_rate: 0.0005
  n_steps: 256
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  opponent_kwargs:
    budget_ms: 20
