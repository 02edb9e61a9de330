algo: ppo
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: nominal
timesteps: 1000000
seed: 2
out_dir: runs/h18i
config: null
resume: null
n_envs: 2
vec_env: pipelined
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent nominal --timesteps 1000000 --seed 2 --out runs/h18i --n-envs 2 --vec-env
  pipelined
cwd: /work/wt_train4
