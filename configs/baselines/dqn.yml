# DQN hyper-parameters (the discrete lattice ids), rl-baselines3-zoo layout (see ppo.yml).
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  n_timesteps: 30000
  n_envs: 2
  # in-process, without the per-env wrapper stack: the same transitions as dummy, faster
  # (benchmarks/bench_rl.py); SubprocVecEnv is slower here (a pipe round trip per step)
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
    nominal:
      # issue 18: the wall time of a 1M-step one-shot PPO seed (about 23 min on one core
      # beside another job) at DQN's rate there (640-1,200 steps/s): 1M steps x 3 seeds
      n_timesteps: 1000000
      eval_freq: 10000
      n_eval_episodes: 50
    gtp:
      scene_pool: 1000
      # issue 18 (item 8's one-shot target): the ego's lattice refined to the 3 waypoint
      # sets x cruise speeds 4-13 m/s by 1 m/s, no wait (30 strategies; saved with the
      # model, SB3Agent.lattice_spec). Its best row against gtp's answer has mean Q 1.066x
      # GTP-UDrive's (gap 0.014) on 100 scenes of base seed 777, 1.064x on the tournament's
      # base seed 18 (so this series is held out on base seed 19); the default 36-strategy
      # lattice's, 1.092x and 1.104x. The learner settings: a 100k-step probe against the
      # default settings (seed 0), stable where those ended in a collision (docs/rl.md)
      env_kwargs:
        lattice: {ego: {v_c: [4, 5, 6, 7, 8, 9, 10, 11, 12, 13], tau: [0]}}
      n_timesteps: 500000
      eval_freq: 10000
      n_eval_episodes: 50
      save_freq: 50000
      policy_kwargs: {net_arch: [128, 128]}
      learning_rate: 5.0e-4
      buffer_size: 100000
      batch_size: 128
      target_update_interval: 1000
      exploration_fraction: 0.1
      exploration_final_eps: 0.02

gtp_env/UnprotectedLeftTurnDiscrete-v0:
  n_timesteps: 40000
