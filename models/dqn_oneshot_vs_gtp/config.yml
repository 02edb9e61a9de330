gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 128
    - 128
  n_timesteps: 500000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 10000
  n_eval_episodes: 50
  save_freq: 50000
  learning_rate: 0.0005
  buffer_size: 100000
  learning_starts: 500
  batch_size: 128
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 1000
  exploration_fraction: 0.1
  exploration_final_eps: 0.02
  gamma: 0.99
  scene_pool: 1000
  env_kwargs:
    lattice:
      ego:
        v_c:
        - 4
        - 5
        - 6
        - 7
        - 8
        - 9
        - 10
        - 11
        - 12
        - 13
        tau:
        - 0
