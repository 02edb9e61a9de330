algo: sac
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: nominal
timesteps: 250000
seed: 2
out_dir: runs/h18t
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent nominal --timesteps 250000 --seed 2 --out runs/h18t --n-envs 2 --vec-env
  flat
cwd: /work/runS
