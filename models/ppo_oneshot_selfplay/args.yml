algo: ppo
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: self
timesteps: 1000000
seed: 0
out_dir: runs/h18g
config: null
resume: null
n_envs: 2
vec_env: pipelined
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent self --timesteps 1000000 --seed 0 --out runs/h18g --n-envs 2 --vec-env
  pipelined
cwd: /work/wt_train2
