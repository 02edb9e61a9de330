# DQN one-shot against gtp with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/dqn_oneshot_discrete_vs_gtp.yml, best of 16 trials of 50k steps
# on the tuning scenes: -0.2491 against the shipped values' -0.2809). Everything else is
# dqn.yml's entry for this opponent (lattice, budget, buffer, evaluation).
#   python -m baselines.seeds --algo dqn --env oneshot_discrete --opponent gtp \
#       --config configs/baselines/dqn_tuned.yml --seeds 0,1,2 --out runs/h18t --reference-agent gtp
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  n_timesteps: 30000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 2000
  n_eval_episodes: 20
  save_freq: 10000
  learning_rate: 1.0e-3
  buffer_size: 50000
  learning_starts: 500
  batch_size: 64
  train_freq: 4
  gradient_steps: 1
  target_update_interval: 500
  exploration_fraction: 0.3
  exploration_final_eps: 0.05
  gamma: 0.99

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  n_timesteps: 30000
  opponents:
    gtp:
      scene_pool: 1000
      env_kwargs:
        lattice: {ego: {v_c: [4, 5, 6, 7, 8, 9, 10, 11, 12, 13], tau: [0]}}
      n_timesteps: 500000
      eval_freq: 10000
      n_eval_episodes: 50
      save_freq: 50000
      buffer_size: 100000
      # the study's chosen values
      policy_kwargs: {net_arch: [128, 128]}
      learning_rate: 3.6337585625607937e-4
      batch_size: 64
      train_freq: 1
      target_update_interval: 500
      exploration_fraction: 0.3
      exploration_final_eps: 0.02
