# SAC hyper-parameters, rl-baselines3-zoo layout (see ppo.yml for the key conventions).
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  n_timesteps: 15000
  n_envs: 2
  # in-process, without the per-env wrapper stack: the same transitions as dummy, faster
  # (benchmarks/bench_rl.py); SubprocVecEnv is slower here (a pipe round trip per step)
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 2000
  n_eval_episodes: 20
  save_freq: 5000
  learning_rate: 1.0e-3
  buffer_size: 100000
  learning_starts: 500
  batch_size: 256
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99
  tau: 0.01
  ent_coef: auto

gtp_env/UnprotectedLeftTurnOneShot-v0:
  n_timesteps: 15000
  opponents:
    # issue 18: about the wall time of a 1M-step PPO seed at SAC's rate (about 173 steps/s
    # on one core of the 2-core AMD EPYC, 2026-12-24 probe: 250k steps in 24 min), a curve
    # point every 10k steps on 50 scenes, as PPO's
    nominal:
      n_timesteps: 250000
      eval_freq: 10000
      n_eval_episodes: 50
    gtp:
      scene_pool: 1000
      n_timesteps: 250000
      eval_freq: 10000
      n_eval_episodes: 50
    # issue 18: about a 1M-step PPO one-shot self-play seed's wall time (1,942 s) at SAC
    # self-play's rate (290 steps/s on one core of the 2-core AMD EPYC beside another job,
    # 2026-12-24 probe: 200k steps in 691 s), so 500k steps
    self:
      n_timesteps: 500000
      eval_freq: 10000
      n_eval_episodes: 50

gtp_env/UnprotectedLeftTurn-v0:
  n_timesteps: 20000
  eval_freq: 4000
  opponents:
    nominal:
      # issue 18: the wall time of a 1M-step PPO seed (about 18 min on one core) at SAC's
      # rate on the shipped env (30 s episodes): about 200 steps/s alone on one core of
      # the 2-core AMD EPYC (125 beside a PPO run, 2026-12-23 probe), so 200k steps
      n_timesteps: 200000
      eval_freq: 10000
    gtp:
      # issue 18: 200k steps x 3 seeds, the floor item 1 sets for receding against gtp
      # (PPO's budget for this opponent); a curve point every 10k steps on 20 scenes
      n_timesteps: 200000
      eval_freq: 10000
      n_eval_episodes: 20
      opponent_kwargs: {budget_ms: 20}   # a re-solve per 0.5 s decision: small anytime budget
