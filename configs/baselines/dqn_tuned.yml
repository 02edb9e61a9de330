# DQN one-shot against gtp with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/dqn_oneshot_discrete_vs_gtp.yml, best of 16 trials of 50k steps
# on the tuning scenes: -0.2491 against the shipped values' -0.2809). Everything else is
# dqn.yml's entry for this opponent (lattice, budget, buffer, evaluation): extends, layered.
#   python -m baselines.seeds --algo dqn --env oneshot_discrete --opponent gtp \
#       --config configs/baselines/dqn_tuned.yml --seeds 0,1,2 --out runs/h18t --reference-agent gtp
extends: dqn.yml

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  opponents:
    gtp:
      # the study's chosen values
      policy_kwargs: {net_arch: [128, 128]}
      learning_rate: 3.6337585625607937e-4
      batch_size: 64
      train_freq: 1
      target_update_interval: 500
      exploration_fraction: 0.3
      exploration_final_eps: 0.02
