algo: dqn
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
opponent: nominal
timesteps: 1000000
seed: 0
out_dir: runs/h18l
config: null
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo dqn --env gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
  --opponent nominal --timesteps 1000000 --seed 0 --out runs/h18l --n-envs 2 --vec-env
  flat
cwd: /work/wt_dqnn
