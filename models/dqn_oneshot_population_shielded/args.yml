algo: dqn
env_id: gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
opponent: mixture
timesteps: 300000
seed: 0
out_dir: runs/h18o
config: configs/baselines/dqn_capped.yml
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo dqn --env gtp_env/UnprotectedLeftTurnOneShotDiscrete-v0
  --opponent mixture --timesteps 300000 --seed 0 --out runs/h18o --n-envs 2 --config
  configs/baselines/dqn_capped.yml --vec-env flat
cwd: /work/main
