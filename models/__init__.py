"""Data package ``agents.models``: the shipped stable-baselines3 policies (``*.zip``), their
README and each run's curves and settings (``<name>/``).

``pyproject.toml`` maps this folder onto ``agents.models`` (``package-dir``), so the
editable install and the wheel both carry it; :func:`agents.resolve.models_dir` finds it
with :mod:`importlib.resources` (``$GTP_UDRIVE_MODELS`` overrides it).
"""
