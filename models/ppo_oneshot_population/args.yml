algo: ppo
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: mixture
timesteps: 300000
seed: 1
out_dir: runs/h18
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent mixture --timesteps 300000 --seed 1 --out runs/h18 --n-envs 2 --vec-env
  flat
cwd: /work/main
