"""Numba-compiled twins of the model's hot loops, on plain arrays.

Each kernel is plain Python compiled by :func:`njit`; ``kernel.py_func`` runs the same
source uncompiled. The kernels know nothing of the model's objects (configs,
trajectories): the model (:mod:`gtp_env.model`) and the environment
(:mod:`gtp_env.envs`) call them with arrays and numbers.

- :mod:`~gtp_env.kernels.gap`: the one scalar gap to collision of two boxes (eqs. 7-8);
- :mod:`~gtp_env.kernels.speed`: the speed plan (DESIGN.md section 5);
- :mod:`~gtp_env.kernels.paths`: clothoid path assembly and sampling (eqs. 1-2);
- :mod:`~gtp_env.kernels.fresnel`: the Fresnel and generalized Fresnel integrals of pyclothoids;
- :mod:`~gtp_env.kernels.g2fit`: the three-arc G2 clothoid fits of pyclothoids, batched;
- :mod:`~gtp_env.kernels.own_terms`: lane boundary, off-road and conflict-zone terms of
  one trajectory;
- :mod:`~gtp_env.kernels.pair`: min GTC and both safety zones of every pair (eqs. 7-12);
- :mod:`~gtp_env.kernels.assembly`: eq. 9 and the assembly of C, the penalty and Q
  (eqs. 13-16), the one copy that the model and the environment share;
- :mod:`~gtp_env.kernels.rowtable`: tables keyed by a row's bits (the solver's payoff memo
  and path store);
- :mod:`~gtp_env.kernels.against`: the solver's payoff call (memo, path store, fits, speed
  plans, pair terms, assembly) in two compiled calls;
- :mod:`~gtp_env.kernels.trajectory`: strategy rows rolled out from their packed paths
  (speed plan and sampling) in one compiled call, for the solver's rollouts;
- :mod:`~gtp_env.kernels.step`: the environment's step (one vehicle's rollout into its
  track buffer, zone scan, observation, payoff of the executed pair).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba


def njit(fn: Callable | None = None, *, inline: bool = False, nogil: bool = True) -> Any:
    """``numba.njit`` with the project's options: cached on disk, the GIL released,
    no fastmath (compiled and numpy code agree to the last bit); ``inline=True``
    inlines the function into its compiled callers; ``nogil=False`` keeps the GIL (a
    kernel that writes to a table the process shares, which two threads must not write
    at once)."""
    options: dict[str, Any] = {"cache": True, "nogil": nogil}
    if inline:
        options["inline"] = "always"
    if fn is None:
        return numba.njit(**options)
    return numba.njit(**options)(fn)
