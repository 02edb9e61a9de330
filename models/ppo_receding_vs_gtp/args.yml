algo: ppo
env_id: gtp_env/UnprotectedLeftTurn-v0
opponent: gtp
timesteps: 400000
seed: 1
out_dir: runs/h18p
config: null
resume: /work/main/models/ppo_receding_vs_gtp/seeds/seed1.zip
n_envs: 2
vec_env: flat
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurn-v0 --opponent
  gtp --timesteps 400000 --seed 1 --out runs/h18p --n-envs 2 --resume /work/main/models/ppo_receding_vs_gtp/seeds/seed1.zip
  --vec-env flat
cwd: /work/runS
