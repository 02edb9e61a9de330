# PPO receding against nominal with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/ppo_receding_vs_nominal.yml, best of 20 trials of 100k steps on
# the tuning scenes). Everything else is ppo.yml's entry for this opponent.
#   python -m baselines.seeds --algo ppo --env receding --opponent nominal --seeds 0,1,2 \
#       --config configs/baselines/ppo_receding_tuned.yml --out runs/h18rt
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  log_std_init_per_dim: [-3.0, -3.0, -2.0, -2.0, -1.0, -1.0]
  n_timesteps: 30000
  n_envs: 2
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

gtp_env/UnprotectedLeftTurn-v0:
  n_timesteps: 40000
  n_steps: 256
  eval_freq: 4000
  opponents:
    nominal:
      n_timesteps: 1000000
      eval_freq: 10000
      # the study's chosen values
      learning_rate: 1.453612369240512e-3
      n_steps: 128
      batch_size: 64
      n_epochs: 3
      clip_range: 0.3
      policy_kwargs: {net_arch: [64, 64]}
      log_std_init_per_dim: [-3.4052, -3.4052, -2.4052, -2.4052, -1.4052, -1.4052]
