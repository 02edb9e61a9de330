# PPO hyper-parameters, rl-baselines3-zoo layout: keyed by Gymnasium id, with a `default:`.
# Each env entry is merged over `default` (baselines.hyperparams.load_hyperparams); an entry's
# `opponents: {<name>: {...}}` is merged last for that opponent (`self` = self-play).
# Training keys (baselines.train_args.TrainArgs): n_timesteps, policy, n_envs, vec_env,
# pipeline_workers, reward_transform, env_kwargs, opponent_kwargs, scene_pool, eval_freq,
# n_eval_episodes, save_freq, torch_threads, log_std_init_per_dim, action_mean_init_per_dim,
# action_residual, no_wait_band. Every other key goes to stable_baselines3.PPO;
# learning_rate and clip_range also take 'lin_<value>', a linear decay from <value> to 0.
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  # initial log std per action dim (x2, y2, x3, y3, v_c, tau): the waypoints x2, y2 are
  # feasible (no curvature / lane penalty) in a band of a few % of their box only
  log_std_init_per_dim: [-3.0, -3.0, -2.0, -2.0, -1.0, -1.0]
  n_timesteps: 30000
  n_envs: 2
  # in-process, without the per-env wrapper stack: the same transitions as dummy, faster
  # (benchmarks/bench_rl.py); SubprocVecEnv is slower here (a pipe round trip per step)
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p   # -Q -> -log(1 + Q): monotone, keeps the optimal policy
  eval_freq: 2000           # environment steps between evaluations
  n_eval_episodes: 20
  save_freq: 10000          # environment steps between checkpoints
  learning_rate: 5.0e-4
  n_steps: 64               # per env: 128 steps per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0

# one step per episode: a contextual bandit (gamma and GAE play no role)
gtp_env/UnprotectedLeftTurnOneShot-v0:
  n_timesteps: 30000
  # the envs in a worker process a step ahead of the learner (baselines/pipeline.py): the
  # same model as flat, about a third faster (benchmarks/bench_rl.py)
  vec_env: pipelined
  opponents:
    nominal:
      # issue 18: 1M steps x 3 seeds, about 720 steps/s on one core beside another job
      # (2026-12-24 probe): about 23 min a seed
      n_timesteps: 1000000
      eval_freq: 10000
      n_eval_episodes: 50
    gtp:
      scene_pool: 1000      # GTP decisions pre-solved once on these scenes (exact in one-shot)
      # issue 18: 1M steps x 3 seeds (880-1,140 steps/s on one core of the 2-core AMD
      # EPYC, 2026-12-25: 15-19 min a seed), a curve point every 10k steps on 50 scenes
      n_timesteps: 1000000
      eval_freq: 10000
      n_eval_episodes: 50
      # issue 18 item 2: the values of its Optuna study (configs/baselines/tuning/
      # ppo_oneshot_vs_gtp.yml, best of 12 trials x 30k steps on the tuning scenes),
      # shipped 2026-12-25 after 3 seeds x 1M beat the earlier values' 3 seeds on held-out
      # scenes (base seeds 18, 46 and 47: models/README.md)
      learning_rate: 9.943866680706798e-4
      n_steps: 128
      batch_size: 64
      n_epochs: 5
      clip_range: 0.3
      policy_kwargs: {net_arch: [128, 128]}
      log_std_init_per_dim: [-3.3507, -3.3507, -2.3507, -2.3507, -1.3507, -1.3507]
    self:
      # issue 18: 1M slot steps (2 per simulated crossing) x 3 seeds, about 1,150 slot
      # steps/s on one core (2026-12-23 probe): about 15 min a seed
      n_timesteps: 1000000
      eval_freq: 10000
    mixture:
      # issue 18 item 5, the population policy: a member per episode, drawn from the scene
      # seed with these weights (agents.mixture); the gtp member's decisions are pre-solved
      # once on the scene pool, as for `gtp`. flat: pipelined does not track the members
      vec_env: flat
      scene_pool: 1000
      opponent_kwargs:
        members: {nominal: 1, gap_acceptance: 1, cautious: 1, aggressive: 1, gtp: 1, random: 1}
      n_timesteps: 300000
      eval_freq: 10000
      n_eval_episodes: 60   # the evaluation scenes draw their members too (10 a member)

gtp_env/UnprotectedLeftTurn-v0:
  n_timesteps: 40000
  n_steps: 256              # ~10 episodes per env per update
  eval_freq: 4000
  opponents:
    nominal:
      # issue 18: 1M steps x 3 seeds on the shipped env (30 s episodes), 880-1,020
      # steps/s on one core (2026-12-23): about 18 min a seed; flat from about 200k
      n_timesteps: 1000000
      eval_freq: 10000
    gtp:
      # issue 18: 400k steps x 3 seeds, about 97 steps/s on one core with the compiled
      # fits of issue 19 (2026-12-23 probe, seed 0): about 70 min a seed. The shipped
      # seeds were trained in two stages: 200k, then each resumed from its 200k model
      # to 400k (--resume, 2026-12-24, sixth session; models/README.md)
      n_timesteps: 400000
      eval_freq: 10000
      n_eval_episodes: 20
      opponent_kwargs: {budget_ms: 20}   # a re-solve per 0.5 s decision: small anytime budget
    self:
      # issue 18: 1M slot steps x 3 seeds on the shipped env (30 s episodes), about 840
      # slot steps/s on one core (2026-12-23 probe): about 20 min a seed
      n_timesteps: 1000000
      eval_freq: 10000
      # out of the self-play wait (docs/rl.md, 2026-12-24 probes): with the defaults both
      # cars stop at their lines from the first evaluation on. Start on the no-wait face
      # (the wait's mean action -1.5, clipped onto tau = 0), with little noise on every
      # dimension (two cars exploring at once collide, and PPO learns to wait from it),
      # and the capped log reward (a collision about 2.3 below a wait, not 6.3)
      action_mean_init_per_dim: [0.0, 0.0, 0.0, 0.0, 0.0, -1.5]
      log_std_init_per_dim: [-3.0, -3.0, -3.0, -3.0, -3.0, -3.0]
      reward_transform: log_capped
      # the constant rate let seed 2 drift back into the wait after 820k (2026-12-24):
      # decayed linearly to 0 over the run (rl-baselines3-zoo's lin_), the late updates
      # move the policy less
      learning_rate: lin_5.0e-4

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  n_timesteps: 30000
  vec_env: pipelined

gtp_env/UnprotectedLeftTurnDiscrete-v0:
  n_timesteps: 40000
  n_steps: 256
