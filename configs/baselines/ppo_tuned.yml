# PPO one-shot against gtp with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/ppo_oneshot_vs_gtp.yml, best of 12 trials of 30k steps on the
# tuning scenes). Everything else is ppo.yml's entry for this opponent.
#   gtp-udrive train --algo ppo --env oneshot --opponent gtp --seed 0 \
#       --config configs/baselines/ppo_tuned.yml -f runs/h18p
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  log_std_init_per_dim: [-3.0, -3.0, -2.0, -2.0, -1.0, -1.0]
  n_timesteps: 30000
  n_envs: 2
  vec_env: flat
  torch_threads: 1
  reward_transform: log1p
  eval_freq: 2000
  n_eval_episodes: 20
  save_freq: 10000
  learning_rate: 5.0e-4
  n_steps: 64
  batch_size: 64
  n_epochs: 10
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0

gtp_env/UnprotectedLeftTurnOneShot-v0:
  n_timesteps: 30000
  vec_env: pipelined
  opponents:
    gtp:
      scene_pool: 1000
      n_timesteps: 1000000
      eval_freq: 10000
      n_eval_episodes: 50
      # the study's chosen values
      learning_rate: 9.943866680706798e-4
      n_steps: 128
      batch_size: 64
      n_epochs: 5
      clip_range: 0.3
      policy_kwargs: {net_arch: [128, 128]}
      log_std_init_per_dim: [-3.3507, -3.3507, -2.3507, -2.3507, -1.3507, -1.3507]
