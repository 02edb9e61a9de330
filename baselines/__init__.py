"""RL baselines on the GTP-UDrive environments (stable-baselines3), and their evaluation.

Training (``gtp-udrive train``):

- :mod:`baselines.train`: PPO, SAC, DQN against a fixed opponent, or self-play, in
  short named steps;
- :mod:`baselines.train_args`: the run's typed, checked arguments (``TrainArgs``),
  from the command line and :mod:`baselines.hyperparams` (``configs/baselines/``);
- :mod:`baselines.envs`: env ids, opponents, the training env stacks and VecEnvs, with
  :mod:`baselines.wrappers`, :mod:`baselines.flat_vec_env`, :mod:`baselines.pipeline`
  and :mod:`baselines.selfplay` (the parameter-sharing self-play VecEnv);
- :mod:`baselines.callbacks` and :mod:`baselines.run_folder`: the evaluation curve,
  progress bar, and the records of a run folder.

Evaluation:

- :mod:`baselines.tournament` (``gtp-udrive evaluate``): every ego against every
  opponent, with :mod:`baselines.tournament_play` (a chunk of scenes in a worker),
  :mod:`baselines.metrics` (per-episode metrics, CIs over seeds) and
  :mod:`baselines.tournament_report` (tables and figures);
- :mod:`baselines.highway_eval` (``gtp-udrive highway-eval``): GTP-UDrive in
  highway-env's intersection.

Importing this package imports nothing heavy; the modules import
stable-baselines3 and torch (the ``rl`` extra).
"""
