"""Data package ``baselines.configs``: the shipped RL hyper-parameters (``<algo>.yml``).

``pyproject.toml`` maps this folder onto ``baselines.configs`` (``package-dir``), so the
editable install and the wheel both carry it; the trainer finds the files with
:mod:`importlib.resources`, never by a path into the checkout.
"""
