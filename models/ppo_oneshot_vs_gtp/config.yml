gtp_env/UnprotectedLeftTurnOneShot-v0:
  policy: MlpPolicy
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
  n_timesteps: 1000000
  n_envs: 2
  vec_env: pipelined
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 10000
  n_eval_episodes: 50
  save_freq: 10000
  learning_rate: 0.0009943866680706798
  n_steps: 128
  batch_size: 64
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.3
  ent_coef: 0.0
  scene_pool: 1000
