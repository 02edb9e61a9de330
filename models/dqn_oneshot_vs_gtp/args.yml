algo: dqn
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
opponent: gtp
timesteps: 500000
seed: 2
out_dir: runs/h18h
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo dqn --env gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
  --opponent gtp --timesteps 500000 --seed 2 --out runs/h18h --n-envs 2 --vec-env
  flat
cwd: /work/wt_train3
