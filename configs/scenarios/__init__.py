"""Data package ``gtp_env.scenarios``: the shipped scenario files (``<name>.yaml``).

``pyproject.toml`` maps this folder onto ``gtp_env.scenarios`` (``package-dir``), so the
editable install and the wheel both carry it; :mod:`gtp_env.config` finds the files with
:mod:`importlib.resources`, never by a path into the checkout.
"""
