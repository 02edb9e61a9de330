backend: rllib
env_id: gtp_env/UnprotectedLeftTurn-v0
policies: independent
timesteps: 200000
seed: 0
out_dir: /tmp/s20/rllib_go
config: /tmp/s20/rllib_go.yml
resume: null
ray_address: null
num_env_runners: 0
num_envs_per_env_runner: 8
num_learners: 0
progress: false
reproduce: gtp-udrive train --backend rllib --env gtp_env/UnprotectedLeftTurn-v0 --policies
  independent --timesteps 200000 --seed 0 --out /tmp/s20/rllib_go --config /tmp/s20/rllib_go.yml
  --num-env-runners 0 --envs-per-runner 8
cwd: /work/main
