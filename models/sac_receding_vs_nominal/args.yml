algo: sac
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: nominal
timesteps: 200000
seed: 0
out_dir: runs/h18d
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  nominal --timesteps 200000 --seed 0 --out runs/h18d --n-envs 2 --vec-env flat
cwd: /work/main
