"""RL baselines on the GTP-UDrive environments (stable-baselines3).

- :mod:`baselines.train`: PPO, SAC, DQN against a fixed opponent, or self-play
  (``gtp-udrive train``, ``python -m baselines.train``);
- :mod:`baselines.selfplay`: the parameter-sharing self-play vectorized env;
- :mod:`baselines.tournament`: every ego against every opponent
  (``gtp-udrive evaluate``, ``python -m baselines.tournament``);
- :mod:`baselines.metrics`: the tournament's per-episode metrics and their
  confidence intervals over seeds;
- :mod:`baselines.common`: hyper-parameter files, wrappers, cached opponents.

Importing this package imports nothing heavy; the modules import
stable-baselines3 and torch (the ``rl`` extra).
"""
