"""The GTP-UDrive model in numpy: strategies, paths, rollouts, payoffs, scenes.

It never imports Gymnasium or PettingZoo. Its hot loops are the compiled kernels of
:mod:`gtp_env.kernels`; the geometry it builds on is :mod:`gtp_env.geometry`.

- :mod:`~gtp_env.model.strategy`: the 6-vector strategy and its named fields;
- :mod:`~gtp_env.model.paths`: clothoid paths through the waypoints (eqs. 1-2);
- :mod:`~gtp_env.model.rollout`: speed plans and trajectories on the time grid;
- :mod:`~gtp_env.model.payoff`: both players' payoffs (eqs. 6-16);
- :mod:`~gtp_env.model.scene`: the state of both vehicles and payoffs from it;
- :mod:`~gtp_env.model.metrics`: episode metrics (stops, critical instant);
- :mod:`~gtp_env.model.frozen`: fast construction of frozen dataclasses.
"""
