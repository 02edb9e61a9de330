algo: ppo
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: gtp
timesteps: 300000
seed: 0
out_dir: runs/h18
config: null
resume: null
n_envs: 2
vec_env: pipelined
progress: true
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent gtp --timesteps 300000 --seed 0 --out runs/h18 --n-envs 2 --vec-env pipelined
cwd: /work/main
