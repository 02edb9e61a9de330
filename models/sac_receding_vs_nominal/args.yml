algo: sac
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: nominal
timesteps: 20000
seed: 0
out_dir: runs/shipped
config: null
resume: null
n_envs: 2
vec_env: dummy
progress: true
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  nominal --timesteps 20000 --seed 0 --out runs/shipped --n-envs 2 --vec-env dummy
cwd: /work/main
