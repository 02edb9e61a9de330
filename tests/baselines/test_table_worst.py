"""baselines.table_worst: the worst member's outcome of every lattice row."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines.table_worst import main, member_name, worst_table


def _table(q, collision, seeds=(1, 2), lattice="L"):
    q = np.asarray(q, dtype=float)
    return {
        "seeds": np.asarray(seeds),
        "obs": np.arange(len(seeds) * 3, dtype=np.float32).reshape(len(seeds), 3),
        "lattice": np.array(lattice),
        "Q": q,
        "collision": np.asarray(collision, dtype=bool),
        "reference_Q": q.min(axis=1),
    }


def test_the_worst_member_decides_each_row():
    a = _table([[0.2, 5.0], [0.3, 0.4]], [[0, 1], [0, 0]])
    b = _table([[0.6, 0.1], [0.3, 900.0]], [[0, 0], [0, 1]])
    w = worst_table([a, b], ["nominal", "gtp"])
    np.testing.assert_array_equal(w["Q"], [[0.6, 5.0], [0.3, 900.0]])
    np.testing.assert_array_equal(w["collision"], [[0, 1], [0, 1]])
    np.testing.assert_array_equal(w["reference_Q"], [0.2, 0.3])
    np.testing.assert_array_equal(w["seeds"], a["seeds"])
    assert json.loads(str(w["members"])) == ["nominal", "gtp"]
    assert "opponent_Q" not in w  # only the fields every member's table has


def test_tables_of_other_scenes_or_lattices_are_refused():
    a = _table([[0.2, 5.0], [0.3, 0.4]], [[0, 1], [0, 0]])
    with pytest.raises(ValueError, match="other seeds"):
        worst_table([a, _table(a["Q"], a["collision"], seeds=(1, 3))], ["a", "b"])
    with pytest.raises(ValueError, match="other lattice"):
        worst_table([a, _table(a["Q"], a["collision"], lattice="M")], ["a", "b"])
    with pytest.raises(ValueError, match="at least 2"):
        worst_table([a], ["a"])
    with pytest.raises(ValueError, match="lacks"):
        worst_table([a, {k: v for k, v in a.items() if k != "collision"}], ["a", "b"])


def test_the_command_names_members_from_the_files(tmp_path, capsys):
    a = _table([[0.2, 5.0], [0.3, 0.4]], [[0, 1], [0, 0]])
    b = _table([[0.6, 0.1], [0.3, 0.5]], [[0, 0], [0, 0]])
    paths = []
    for name, t in (("t41_gap_acceptance", a), ("t41_gtp", b)):
        np.savez(tmp_path / f"{name}.npz", **t)
        paths.append(str(tmp_path / f"{name}.npz"))
    assert member_name(paths[0]) == "gap_acceptance"
    assert main([*paths, "--out", str(tmp_path / "w.npz")]) == 0
    with np.load(tmp_path / "w.npz") as f:
        assert json.loads(str(f["members"])) == ["gap_acceptance", "gtp"]
    assert "25.0% of rows unsafe" in capsys.readouterr().out
    assert main([paths[0], "--out", str(tmp_path / "x.npz")]) == 2
