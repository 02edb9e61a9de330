# configs/baselines/ppo_tuned.yml was removed on 2026-12-25 when its values became ppo.yml's
# entry for this opponent: the same command without --config trains with these values
# (tests/baselines/test_shipped_configs.py holds ppo.yml to config.yml here).
algo: ppo
env_id: gtp_env/UnprotectedLeftTurnOneShot-v0
opponent: gtp
timesteps: 1000000
seed: 1
out_dir: runs/h18p
config: configs/baselines/ppo_tuned.yml
resume: null
n_envs: 2
vec_env: pipelined
progress: false
reproduce: gtp-udrive train --algo ppo --env gtp_env/UnprotectedLeftTurnOneShot-v0
  --opponent gtp --timesteps 1000000 --seed 1 --out runs/h18p --n-envs 2 --config
  configs/baselines/ppo_tuned.yml --vec-env pipelined
cwd: /work/main
