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

gtp_env/UnprotectedLeftTurnDiscrete-v0:
  n_timesteps: 40000
