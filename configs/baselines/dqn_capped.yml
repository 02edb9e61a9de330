# DQN against gtp, one-shot, with the capped log reward and a lattice with GTP-UDrive's end
# point (issue 18, 2026-12-24; the model dqn_oneshot_vs_gtp_capped, alias dqn_gtp_capped).
# A file of its own because dqn.yml's one-shot gtp entry is the shipped dqn_gtp's; train with
#   gtp-udrive train --algo dqn --env oneshot_discrete --opponent gtp --config configs/baselines/dqn_capped.yml
# Everything it does not set is dqn.yml's (extends: layered, baselines.hyperparams.read_config).
extends: dqn.yml

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  opponents:
    gtp:
      # issue 18 (item 8's one-shot target), 2026-12-24. The lattice: 2 waypoint sets x
      # cruise speeds 4-13 m/s by 0.5, no wait (38 strategies; saved with the model,
      # SB3Agent.lattice_spec). Its end point y3 = 5.8 m is GTP-UDrive's mean (5.78) on
      # 2,000 scenes drawn from seed 424242 (the nominal 5.25 m of the older lattices cost
      # them about 0.01 of Q on every scene); x3 -4.5 and -6.0 m span its spread. Its best
      # row against gtp's answer has mean Q 1.020x GTP-UDrive's (gap 0.004) on 300
      # tuning scenes of base seed 777; the last lattice (3 sets x 4-13 by 1, y3 5.25),
      # 1.064x (gap 0.013). The reward and the net: on a table-driven copy of this bandit
      # (the same Q of every row of 4,000 scenes of seed 424242, judged on 500 scenes of
      # base seed 777) log1p left the DQN at a regret of 0.02-0.03 over the best row with
      # a collision now and then, log_capped well under it (docs/rl.md); a 256 x 256 x 256
      # net was no better there than 128 x 128. Held out on base seed 20 (and 21): its
      # median scene is within 6% of GTP-UDrive's, but it collides in 0.2-0.5% of scenes
      # where dqn.yml's log1p model collided in none of the same 1,000 (docs/rl.md).
      env_kwargs:
        lattice:
          ego:
            waypoints: [[0.4, 3.9, -4.5, 5.8], [0.4, 3.9, -6.0, 5.8]]
            v_c: [4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0, 10.5, 11.0,
                  11.5, 12.0, 12.5, 13.0]
            tau: [0]
      # the learner is dqn.yml's gtp entry's (net, rate, buffer, budget); the reward and the
      # scene pool differ
      reward_transform: log_capped
      scene_pool: 4000

    mixture:
      # issue 18 item 5, a population policy that goes (2026-12-24): the gtp entry's reward
      # and net against the opponent mixture of ppo.yml's population policy (a member per
      # episode, drawn from the scene seed; the gtp member pre-solved on the pool), on a
      # lattice that can wait at the line: 2 waypoint sets x cruise 4-13 m/s by 1 x a wait
      # of 0-4 s (100 strategies). Without the waits no strategy is safe against every
      # member in many scenes (79% of the rows of 4,000 pool scenes unsafe for one of them)
      # and the shielded policy collided in 1-5.5% against each member; with them every one
      # of 100 tuning scenes (base seed 777) has a strategy safe against all six (43% of the
      # rows unsafe). Shipped shielded (baselines.safety_critic --label both) as
      # dqn_oneshot_population_shielded (alias dqn_population).
      env_kwargs:
        lattice:
          ego:
            waypoints: [[0.4, 3.9, -4.5, 5.8], [0.4, 3.9, -6.0, 5.8]]
            v_c: [4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0]
            tau: [0.0, 1.0, 2.0, 3.0, 4.0]
      opponent_kwargs:
        members: {nominal: 1, gap_acceptance: 1, cautious: 1, aggressive: 1, gtp: 1, random: 1}
      reward_transform: log_capped
      scene_pool: 4000
      n_timesteps: 300000
      eval_freq: 10000
      n_eval_episodes: 60
      save_freq: 50000
      policy_kwargs: {net_arch: [128, 128]}
      learning_rate: 5.0e-4
      buffer_size: 100000
      batch_size: 128
      target_update_interval: 1000
      exploration_fraction: 0.1
      exploration_final_eps: 0.02
