backend: rllib
env_id: gtp_env/UnprotectedLeftTurn-v0
policies: shared
timesteps: 500000
seed: 2
out_dir: /work/runW/runs/h18x
config: null
resume: null
ray_address: null
num_env_runners: 0
num_envs_per_env_runner: 8
num_learners: 0
progress: false
reproduce: gtp-udrive train --backend rllib --env gtp_env/UnprotectedLeftTurn-v0 --policies
  shared --timesteps 500000 --seed 2 --out /work/runW/runs/h18x --num-env-runners
  0 --envs-per-runner 8
cwd: /work/runW
