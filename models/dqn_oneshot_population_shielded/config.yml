gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  policy: MlpPolicy
  policy_kwargs:
    net_arch:
    - 128
    - 128
  n_timesteps: 300000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log_capped
  eval_freq: 10000
  n_eval_episodes: 60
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
        - 5.0
        - 6.0
        - 7.0
        - 8.0
        - 9.0
        - 10.0
        - 11.0
        - 12.0
        - 13.0
        tau:
        - 0.0
        - 1.0
        - 2.0
        - 3.0
        - 4.0
  opponent_kwargs:
    members:
      nominal: 1
      gap_acceptance: 1
      cautious: 1
      aggressive: 1
      gtp: 1
      random: 1
  scene_pool: 4000
