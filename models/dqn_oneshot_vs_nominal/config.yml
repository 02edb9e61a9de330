gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 64
    - 64
  n_timesteps: 1000000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 10000
  n_eval_episodes: 50
  save_freq: 10000
  learning_rate: 0.001
  buffer_size: 50000
  learning_starts: 500
  batch_size: 64
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  gamma: 0.99
