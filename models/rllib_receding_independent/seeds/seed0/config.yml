gtp_env/UnprotectedLeftTurn-v0:
  clip_param: 0.2
  entropy_coeff: 0.0
  eval_freq: 4000
  gamma: 0.99
  lambda_: 0.95
  log_std_init_per_dim:
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  lr: 0.0005
  minibatch_size: 64
  model:
    fcnet_activation: tanh
    fcnet_hiddens:
    - 64
    - 64
    free_log_std: true
    vf_share_layers: false
  n_eval_episodes: 20
  n_timesteps: 500000
  num_env_runners: 0
  num_envs_per_env_runner: 8
  num_epochs: 10
  num_learners: 0
  policies: independent
  reward_transform: log_capped
  torch_threads: 1
  train_batch_size_per_learner: 1024
  vf_clip_param: 10.0
  action_mean_init_per_dim:
  - 0
  - 0
  - 0
  - 0
  - 0
  - -1.5
