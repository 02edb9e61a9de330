backend: rllib
env_id: gtp_env/UnprotectedLeftTurn-v0
policies: independent
timesteps: 500000
seed: 1
out_dir: /work/runV/runs/h18w
config: null
resume: null
ray_address: null
num_env_runners: 0
num_envs_per_env_runner: 8
num_learners: 0
progress: false
reproduce: gtp-udrive train --backend rllib --env gtp_env/UnprotectedLeftTurn-v0 --policies
  independent --timesteps 500000 --seed 1 --out /work/runV/runs/h18w --num-env-runners
  0 --envs-per-runner 8
cwd: /work/runV
