algo: ppo
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: self
timesteps: 1000000
seed: 1
out_dir: runs/h18u
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  self --timesteps 1000000 --seed 1 --out runs/h18u --n-envs 2 --vec-env flat
cwd: /work/runU
