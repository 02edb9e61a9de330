# SAC with a no-wait band on its wait action (issue 18 item 7, docs/rl.md "A no-wait band
# on SAC's wait action"): SB3's tanh squashing never reaches the action -1 ("do not stop"),
# so every plain SAC decision plans a wait; with `no_wait_band: 0.25` the lowest quarter of
# the wait action's range plays "no wait" (agents/wait_band.py), saved in the model.
#   python -m baselines.seeds --algo sac --env receding --opponent nominal \
#       --config configs/baselines/sac_band.yml --seeds 0,1,2 --out runs/h18b \
#       --ship sac_receding_band_vs_nominal --reference-agent gap_acceptance
# The band (0.25) was set before any run. Everything else is configs/baselines/sac.yml's.
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  n_timesteps: 15000
  n_envs: 2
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
  no_wait_band: 0.25

gtp_env/UnprotectedLeftTurn-v0:
  n_timesteps: 20000
  eval_freq: 4000
  opponents:
    nominal:
      # sac.yml's budget for this series: a 1M-step PPO seed's wall time at SAC's rate
      n_timesteps: 200000
      eval_freq: 10000
