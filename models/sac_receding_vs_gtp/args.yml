algo: sac
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: gtp
timesteps: 200000
seed: 2
out_dir: runs/h18s
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  gtp --timesteps 200000 --seed 2 --out runs/h18s --n-envs 2 --vec-env flat
cwd: /work/runS
