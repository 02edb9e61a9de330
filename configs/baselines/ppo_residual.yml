# PPO with residual actions (issue 18 item 7): the policy's action is a correction around
# the scene's nominal strategy (agents/residual.py), a = clip(nominal + scale * r, -1, 1).
# The wrapper is saved in the model (`action_residual`) and played by agents.SB3Agent.
#   python -m baselines.seeds --algo ppo --env oneshot --opponent gtp --config \
#       configs/baselines/ppo_residual.yml --seeds 0,1,2 --out runs/h18r \
#       --ship ppo_oneshot_residual_vs_gtp --reference-agent gtp
# Layout and keys as configs/baselines/ppo.yml.
default:
  policy: MlpPolicy
  policy_kwargs: {net_arch: [64, 64]}
  n_timesteps: 30000
  n_envs: 2
  vec_env: flat             # the residual reads each env's scene as it steps: not pipelined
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
  # reach of the correction per action dim (x2, y2, x3, y3, v_c, tau), normalized units:
  # the waypoints stay in the narrow band of feasible paths about the lane centre, the
  # cruise speed spans half its box either side of the current speed, the wait a quarter
  # of its box
  action_residual: {anchor: nominal, scale: [0.1, 0.1, 0.2, 0.2, 1.0, 0.5]}
  log_std_init_per_dim: [-1.0, -1.0, -1.0, -1.0, -1.0, -1.0]

gtp_env/UnprotectedLeftTurnOneShot-v0:
  opponents:
    gtp:
      scene_pool: 1000      # GTP decisions pre-solved once on these scenes (exact in one-shot)
      n_timesteps: 300000
      eval_freq: 10000
      n_eval_episodes: 50
    mixture:
      scene_pool: 1000
      opponent_kwargs:
        members: {nominal: 1, gap_acceptance: 1, cautious: 1, aggressive: 1, gtp: 1, random: 1}
      n_timesteps: 300000
      eval_freq: 10000
      n_eval_episodes: 60
