# qnet_oneshot_population (alias qnet_population): a Q-network fitted on the worst member's
# payoff tables (baselines.table_worst, baselines.table_qnet); docs/rl.md, "A population
# net fitted on the worst member's tables"
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
members: [nominal, gap_acceptance, gtp, ppo, sac]   # one table per member, the same scenes
lattice_of: models/dqn_oneshot_population_shielded.zip   # 2 waypoint sets x v_c 4-13 m/s x tau 0-4 s (100 rows)
tables: base seed 41, 2,000 scenes per member
target: the worst member's Q per row (largest Q, a collision against any member)
qnet:
  hidden: [256, 256, 256]
  epochs: 150
  lr: 1.0e-3            # Adam, cosine-annealed to 0
  batch: 256
  target: log_capped    # each row's reward, -log(1 + min(Q, 5) / 0.01)
  unsafe_weight: 0.1    # an unsafe row's squared error against a safe row's 1
critic: none            # a critic (0.005, penalty 100) made it wait in 93% of the scenes
