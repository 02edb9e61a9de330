algo: sac
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: self
timesteps: 500000
seed: 2
out_dir: runs/h18z
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent self --timesteps 500000 --seed 2 --out runs/h18z --n-envs 2 --vec-env
  flat
cwd: /work/runS2
