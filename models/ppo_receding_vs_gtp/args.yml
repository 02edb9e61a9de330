algo: ppo
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: gtp
timesteps: 200000
seed: 0
out_dir: runs/h18e
config: /tmp/s4/ppo_probe_gtp.yml
resume: null
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  gtp --timesteps 200000 --seed 0 --out runs/h18e --n-envs 2 --config /tmp/s4/ppo_probe_gtp.yml
  --vec-env flat
cwd: /work/main
