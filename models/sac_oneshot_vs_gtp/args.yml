algo: sac
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: gtp
timesteps: 250000
seed: 2
out_dir: runs/h18q
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo sac --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent gtp --timesteps 250000 --seed 2 --out runs/h18q --n-envs 2 --vec-env
  flat
cwd: /work/run18
