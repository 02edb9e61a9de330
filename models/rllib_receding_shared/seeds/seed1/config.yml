gtp_env/UnprotectedLeftTurn-v0:
  n_timesteps: 500000
  policies: shared
  num_env_runners: 0
  num_envs_per_env_runner: 8
  num_learners: 0
  torch_threads: 1
  reward_transform: log_capped
  eval_freq: 4000
  n_eval_episodes: 20
  log_std_init_per_dim:
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  - -3.0
  model:
    fcnet_hiddens:
    - 64
    - 64
    fcnet_activation: tanh
    vf_share_layers: false
    free_log_std: true
  lr: 0.0005
  gamma: 0.99
  lambda_: 0.95
  clip_param: 0.2
  vf_clip_param: 10.0
  entropy_coeff: 0.0
  train_batch_size_per_learner: 1024
  minibatch_size: 64
  num_epochs: 10
  action_mean_init_per_dim:
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - 0.0
  - -1.5
