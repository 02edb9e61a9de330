# RLlib multi-agent PPO (gtp-udrive train --backend rllib), rl-baselines3-zoo layout: keyed by
# Gymnasium id, with a `default:`. Each env entry is merged over `default`
# (baselines.hyperparams.load_hyperparams); an entry's `opponents: {<policies>: {...}}` is
# merged last for that policies variant (`independent` or `shared`).
# Keys (baselines.rllib_args.RLlibArgs): n_timesteps, policies, num_env_runners,
# num_envs_per_env_runner, num_learners, torch_threads, reward_transform, env_kwargs,
# eval_freq, n_eval_episodes, log_std_init_per_dim, model (the fields of ray.rllib's
# DefaultModelConfig; an env entry's `model` replaces the default's whole). Every other key
# goes to ray.rllib PPOConfig.training (checked against its arguments).
default:
  n_timesteps: 20000          # environment steps (one per joint action of both agents)
  policies: independent       # one module per agent; `shared`: one module drives both
  num_env_runners: null       # null: the free cores (the session's CPUs - 1 if >= 2, else 0)
  # envs stepped together by each runner (one batched forward pass): RLlib's cost per step
  # (connectors, episode records) is mostly per call, and a one-shot episode is one step
  num_envs_per_env_runner: 16
  num_learners: 0             # 0: the learner in the driver process
  torch_threads: 1            # torch threads of the driver (its learner)
  reward_transform: log1p     # -Q -> -log(1 + Q), as the SB3 baselines (raw -Q in infos)
  eval_freq: 4000             # environment steps between evaluations (and checkpoints)
  n_eval_episodes: 20
  # the waypoints x2, y2 are feasible (no curvature / lane penalty) in a band of a few % of
  # their box only: small initial noise there, as the SB3 PPO config (needs free_log_std)
  log_std_init_per_dim: [-3.0, -3.0, -2.0, -2.0, -1.0, -1.0]
  model:
    fcnet_hiddens: [64, 64]
    fcnet_activation: tanh
    vf_share_layers: false
    free_log_std: true
  lr: 5.0e-4
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  vf_clip_param: 10.0         # returns are in [-10, 0] after the log transform
  entropy_coeff: 0.0
  train_batch_size_per_learner: 512   # environment steps per update (each module: its agents' steps)
  minibatch_size: 64
  num_epochs: 10

# one step per episode: a contextual bandit per agent (gamma and GAE play no role)
gtp_env/UnprotectedLeftTurnOneShot-v0:
  n_timesteps: 20000

gtp_env/UnprotectedLeftTurn-v0:
  # the shipped models/rllib_receding_{independent,shared} (issue 18 item 6): a speed probe
  # (8,192 steps, 2 modules, the driver sampling on one core at nice 10, AMD EPYC) made
  # 190 steps/s with the evaluations, so 200k steps (5x the former 40k) is about 17 min
  # of one core per variant
  n_timesteps: 200000
  num_envs_per_env_runner: 8
  train_batch_size_per_learner: 1024
  opponents:
    # out of the wait (docs/rl.md, 2026-12-24): both modules start on the no-wait face (the
    # wait's mean action -1.5, clipped onto tau = 0) with little noise and the capped log
    # reward, as the SB3 self-play entry; the shipped rllib_receding_independent is seed 0
    # trained 200k steps and resumed to 500k. One module for both cars (shared) gets the
    # same entry (2026-12-24, fourth session: with the env entry alone it waited at its
    # line in every episode, 200k steps)
    independent: &out_of_the_wait
      n_timesteps: 500000
      reward_transform: log_capped
      log_std_init_per_dim: [-3.0, -3.0, -3.0, -3.0, -3.0, -3.0]
      action_mean_init_per_dim: [0.0, 0.0, 0.0, 0.0, 0.0, -1.5]
    shared: *out_of_the_wait

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  log_std_init_per_dim: null
  model: {fcnet_hiddens: [64, 64], fcnet_activation: tanh, vf_share_layers: false}

gtp_env/UnprotectedLeftTurnDiscrete-v0:
  n_timesteps: 40000
  log_std_init_per_dim: null
  model: {fcnet_hiddens: [64, 64], fcnet_activation: tanh, vf_share_layers: false}
  train_batch_size_per_learner: 1024
