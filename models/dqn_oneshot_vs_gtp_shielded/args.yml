algo: dqn
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
opponent: gtp
timesteps: 500000
seed: 1
out_dir: runs/h18k
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo dqn --env gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
  --opponent gtp --timesteps 500000 --seed 1 --out runs/h18k --n-envs 2 --vec-env
  flat
cwd: /work/wt_dqng
