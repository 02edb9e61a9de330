"""gtp_env.model.frozen builds the same objects as the frozen dataclasses' own __init__."""

from __future__ import annotations

import dataclasses
import pickle

import numpy as np
import pytest

from gtp_env import initial_scene, load_scenario
from gtp_env.model.frozen import frozen
from gtp_env.model.scene import Scene, VehicleState


def test_initial_scene_equals_the_dataclass_built_normally():
    cfg = load_scenario("default")
    fast = initial_scene(cfg, 7)
    rng = np.random.default_rng(7)
    states = {a: VehicleState(s=-rng.uniform(*_range(cfg, a, "distance")),
                              v=rng.uniform(*_range(cfg, a, "speed"))) for a in ("ego", "opponent")}  # fmt: skip
    slow = Scene(config=cfg, **states)
    assert fast == slow and repr(fast) == repr(slow)
    assert pickle.loads(pickle.dumps(fast)) == slow
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.time = 1.0


def test_frozen_takes_every_field():
    st = frozen(VehicleState, s=-3.0, v=5.0, waypoints=None)
    assert st == VehicleState(s=-3.0, v=5.0) and dataclasses.replace(st, v=6.0).v == 6.0


def _range(cfg, agent, key):
    r = getattr(cfg.player(agent), key)
    return r.low, r.high
