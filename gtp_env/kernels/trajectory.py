"""Strategy rows rolled out from their packed paths in one compiled call: the speed plan,
then the path sampled at the reached arc lengths (canonical frame and world).

:func:`gtp_env.model.rollout.rollout` does the same in two calls with the Python of
:func:`~gtp_env.model.rollout.plan_speeds` and :func:`~gtp_env.model.rollout.sample_profiles`
between them; the solver rolls one strategy of the other player out at every check of a
warm re-solve (:meth:`agents.gtp.game.Game.rollout`), where that Python was most of the
cost. The same compiled functions run on the same values, so the numbers are the same to
the last bit (``tests/kernels/test_trajectory.py``).
"""

from __future__ import annotations

import numpy as np

from gtp_env.kernels import njit
from gtp_env.kernels import paths as path_kernel
from gtp_env.kernels import respond as respond_kernel
from gtp_env.kernels import speed as speed_kernel

P = respond_kernel


def _roll_rows(seg, s_end, s0, v0, v_c, tau, params, n_steps, gl_u, gl_w2):
    """Rows of packed paths ``seg`` (7, N, K) (:attr:`gtp_env.model.paths.PathBatch.packed`,
    their last arc lengths ``s_end`` (N,) [m]) driven from ``s0`` [m], ``v0`` [m/s] (N,
    each) at cruise speeds ``v_c`` [m/s] with waits ``tau`` [s] (N,); ``params``: the
    player's :data:`gtp_env.kernels.respond.PARAMS`.

    Returns:
        ``(s, v, stop_skipped, xc, yc, thetac, kappa, x, y, theta)``: arc length [m] and
        speed [m/s] (N, T), whether a wait was asked but no stop was possible (N,), the
        canonical pose [m, m, rad], the curvature [1/m] and the world pose, each (N, T).
    """
    n = seg.shape[1]
    T = n_steps + 1
    p = params
    s = np.empty((n, T))
    v = np.empty((n, T))
    skipped = np.zeros(n, dtype=np.bool_)
    speed_kernel._compiled(
        seg[0], seg[4], seg[5], seg[6], s0, v0, v_c, tau, p[P.A_MAX], p[P.B_MAX], p[P.B_PLAN],
        p[P.A_LAT], p[P.DT], n_steps, p[P.DS], p[P.S_STOP], p[P.STOP_REACH], s, v, skipped,
    )  # fmt: skip
    xc, yc, thc, kappa, x, y, th = path_kernel.sample_packed(
        seg, s_end, s, gl_u, gl_w2, p[P.PHI], p[P.CX], p[P.CY]
    )
    return s, v, skipped, xc, yc, thc, kappa, x, y, th


roll_rows = njit(_roll_rows)
