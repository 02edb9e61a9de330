# DQN one-shot against nominal with the values of its Optuna study (issue 18 item 2;
# configs/baselines/tuning/dqn_oneshot_discrete_vs_nominal.yml, best of 12 trials of 50k
# steps on the tuning scenes: -0.2504 against the shipped values' -0.2664). Everything else
# is dqn.yml's entry for this opponent (lattice, budget, evaluation): extends, layered.
#   python -m baselines.seeds --algo dqn --env oneshot_discrete --opponent nominal \
#       --config configs/baselines/dqn_nominal_tuned.yml --seeds 0,1,2 --out runs/h18dn \
#       --reference-agent gtp
extends: dqn.yml

gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0:
  opponents:
    nominal:
      # the study's chosen values
      policy_kwargs: {net_arch: [256, 256]}
      learning_rate: 9.658179826892162e-4
      batch_size: 32
      train_freq: 4
      target_update_interval: 250
      exploration_fraction: 0.1
      exploration_final_eps: 0.1
