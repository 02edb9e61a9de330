# SAC with a no-wait band on its wait action (issue 18 item 7, docs/rl.md "A no-wait band
# on SAC's wait action"): SB3's tanh squashing never reaches the action -1 ("do not stop"),
# so every plain SAC decision plans a wait; with `no_wait_band: 0.25` the lowest quarter of
# the wait action's range plays "no wait" (agents/wait_band.py), saved in the model.
#   python -m baselines.seeds --algo sac --env receding --opponent nominal \
#       --config configs/baselines/sac_band.yml --seeds 0,1,2 --out runs/h18b \
#       --ship sac_receding_band_vs_nominal --reference-agent gap_acceptance
# The band (0.25) was set before any run. Everything else is configs/baselines/sac.yml's
# (extends, layered).
extends: sac.yml

default:
  no_wait_band: 0.25
