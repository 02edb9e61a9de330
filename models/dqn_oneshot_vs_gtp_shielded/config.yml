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
  reward_transform: log_capped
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
  env_kwargs:
    lattice:
      ego:
        waypoints:
        - - 0.4
          - 3.9
          - -4.5
          - 5.8
        - - 0.4
          - 3.9
          - -6.0
          - 5.8
        v_c:
        - 4.0
        - 4.5
        - 5.0
        - 5.5
        - 6.0
        - 6.5
        - 7.0
        - 7.5
        - 8.0
        - 8.5
        - 9.0
        - 9.5
        - 10.0
        - 10.5
        - 11.0
        - 11.5
        - 12.0
        - 12.5
        - 13.0
        tau:
        - 0
  scene_pool: 4000
