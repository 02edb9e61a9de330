"""Shared checks of the vectorized-env tests."""

from __future__ import annotations

import numpy as np
import pytest


def _assert_same_vec_step(a: tuple, b: tuple) -> None:
    """Two VecEnv steps ``(obs, rewards, dones, infos)`` are the same (infos: the same keys in
    the same order and values; the Monitor's wall time ``"t"`` aside)."""
    (oa, ra, da, ia), (ob, rb, db, ib) = a, b
    np.testing.assert_array_equal(oa, ob)
    np.testing.assert_array_equal(ra, rb)
    np.testing.assert_array_equal(da, db)
    for x, y in zip(ia, ib, strict=True):
        assert list(x) == list(y)
        for key in x:
            if key == "terminal_observation":
                np.testing.assert_array_equal(x[key], y[key])
            elif key == "episode":
                assert (x[key]["r"], x[key]["l"]) == (y[key]["r"], y[key]["l"])
            else:
                assert x[key] == y[key], key


@pytest.fixture
def same_vec_step():
    """:func:`_assert_same_vec_step`."""
    return _assert_same_vec_step
