# qnet_oneshot_vs_gtp_shielded (alias qnet_gtp): the settings of its fit (baselines.table_qnet)
# and of its critic (baselines.table_critic fit); docs/rl.md, "fifth stage"
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
opponent: gtp
lattice_of: models/dqn_oneshot_vs_gtp_capped.zip   # 2 waypoint sets x cruise 4-13 m/s by 0.5, no wait (38 rows)
tables: [train26, train27, mined28, mined29, mined30, mined31]   # 53,262 scenes
qnet:
  hidden: [256, 256, 256]
  epochs: 150
  lr: 1.0e-3            # Adam, cosine-annealed to 0
  batch: 256
  target: log_capped    # each row's reward, -log(1 + min(Q, 5) / 0.01)
  unsafe_weight: 0.1    # an unsafe row's squared error against a safe row's 1
critic:
  hidden: [256, 256, 256]
  epochs: 60
  threshold: 0.005      # rows with p(unsafe) >= 0.005 refused
  penalty: 100          # argmax q - 100 p among the rows let through
