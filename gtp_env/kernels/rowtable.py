"""Tables keyed by a row's bits, compiled: the solver's memo of payoffs and its path store.

A best-response search asks for the payoffs of batches of strategy rows, many of them
asked before (:class:`agents.gtp.game.Game`); its path store keeps the fitted paths by
waypoint row (:class:`agents.gtp.game.PathStore`). Both look rows up by their exact bits
(a row's float64 fields viewed as int64: ``-0.0`` and ``0.0`` are different keys), in
compiled code (:mod:`gtp_env.kernels.against` chains these lookups with the payoff
kernels).

Tables are ``numba.typed.Dict`` objects from :func:`strategy_table` (6 fields to a float)
and :func:`waypoint_table` (4 fields to a store index).
"""

from __future__ import annotations

import numpy as np
from numba import types
from numba.typed import Dict

from gtp_env.kernels import njit

STRATEGY_KEY = types.UniTuple(types.int64, 6)
WAYPOINT_KEY = types.UniTuple(types.int64, 4)


@njit
def strategy_table():
    """An empty table from a strategy row's bits (6 fields) to a float (a payoff or a bound).

    (Made in compiled code: ``Dict.empty`` called from Python takes about 0.5 ms.)"""
    return Dict.empty(key_type=STRATEGY_KEY, value_type=types.float64)


@njit
def waypoint_table():
    """An empty table from a waypoint row's bits (4 fields) to a store index."""
    return Dict.empty(key_type=WAYPOINT_KEY, value_type=types.int64)


def bits(a: np.ndarray) -> np.ndarray:
    """The int64 view of a C-contiguous float64 array (its rows' keys)."""
    return np.ascontiguousarray(a, dtype=np.float64).view(np.int64)


@njit(inline=True)
def _key6(b, i):
    return (b[i, 0], b[i, 1], b[i, 2], b[i, 3], b[i, 4], b[i, 5])


@njit(inline=True)
def _key4(b, i):
    return (b[i, 0], b[i, 1], b[i, 2], b[i, 3])


@njit
def lookup_payoffs(b, above, use_above, memo, bounds, q, slot, need_rows, need_bar):
    """Each row's known payoff, and the distinct rows still to evaluate.

    Args:
        b: (N, 6) int64, the rows' bits; above: (N,) each row's threshold (read only
            with ``use_above``); memo: the exact payoffs of this other trajectory;
            bounds: the player's lower bounds of Q.
        q: (N,) out: the payoff (or a bound that reaches ``above``) where known.
        slot: (N,) out: the index of the row's entry in ``need_rows`` (-1: known).
        need_rows, need_bar: (N,) out: each distinct row to evaluate (its first
            occurrence) and the highest threshold among its occurrences (-inf without
            ``use_above``).

    Returns:
        How many distinct rows are to be evaluated (the first entries of ``need_rows``).
    """
    n = b.shape[0]
    local = Dict.empty(key_type=STRATEGY_KEY, value_type=types.int64)
    m = 0
    for i in range(n):
        k = _key6(b, i)
        slot[i] = -1
        if k in memo:
            q[i] = memo[k]
            continue
        bar = above[i] if use_above else -np.inf
        if use_above and k in bounds:
            bnd = bounds[k]
            if bnd >= bar:
                q[i] = bnd
                continue
        if k in local:
            j = local[k]
            if bar > need_bar[j]:
                need_bar[j] = bar
        else:
            j = m
            local[k] = j
            need_rows[j] = i
            need_bar[j] = bar
            m += 1
        slot[i] = j
    return m


@njit(nogil=False)  # the path store is the process's: read with the GIL held
def lookup_paths(b, index, idx, missing):
    """Store indices of waypoint rows ``b`` (N, 4) into ``idx`` (-1: not stored), and the
    first occurrence of each distinct missing row into ``missing``; returns their count."""
    local = Dict.empty(key_type=WAYPOINT_KEY, value_type=types.int64)
    m = 0
    for i in range(b.shape[0]):
        k = _key4(b, i)
        if k in index:
            idx[i] = index[k]
        else:
            idx[i] = -1
            if k in local:
                continue
            local[k] = i
            missing[m] = i
            m += 1
    return m


@njit(nogil=False)
def store_paths(b, rows, at, index, idx):
    """Index the waypoint rows ``b[rows]`` at store slots ``at, at + 1, ...``, then fill
    every row's ``idx`` from the index."""
    for j in range(rows.shape[0]):
        index[_key4(b, rows[j])] = at + j
    for i in range(b.shape[0]):
        if idx[i] < 0:
            idx[i] = index[_key4(b, i)]
