"""baselines.median_curves: the per-seed median and penalized-scene figure of a seeds series."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines import median_curves

ONESHOT = "gtp_env/UnprotectedLeftTurnOneShot-v0"


def _series(tmp_path, n_runs=2, missing=False, successes=False):
    runs = {}
    for k in range(n_runs):
        run = tmp_path / f"dqn_oneshot_discrete_vs_gtp_seed{k}"
        run.mkdir()
        # the run's opponent and evaluation scenes, which the reference plays
        (run / "args.yml").write_text("opponent: nominal\n")
        (run / "config.yml").write_text(f"{ONESHOT}:\n  n_eval_episodes: 3\n")
        if not (missing and k == 1):
            results = np.full((4, 3), -0.25)
            results[2, 1] = -300.0  # one collision in the third evaluation
            extra = {"successes": results > -5} if successes else {}
            np.savez(
                run / "evaluations.npz", timesteps=np.arange(1, 5) * 1000, results=results, **extra
            )
        runs[str(k)] = {"run_dir": str(run)}
    manifest = tmp_path / "series_seeds.json"
    manifest.write_text(json.dumps({"name": "dqn_oneshot_discrete_vs_gtp", "seeds": runs}))
    return manifest


def test_the_figure_is_written(tmp_path):
    out = tmp_path / "median.png"
    assert median_curves.main([str(_series(tmp_path)), "--out", str(out)]) == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*"))  # written atomically, no temporary left


def _png_width(path):
    return int.from_bytes(path.read_bytes()[16:20], "big")


def test_the_cleared_share_gets_a_panel_and_the_reference_can_be_left_out(tmp_path, monkeypatch):
    from baselines import curves

    def no_reference(*args, **kwargs):
        raise AssertionError("no reference agent was asked for")

    monkeypatch.setattr(curves, "scene_payoffs", no_reference)
    out = tmp_path / "cleared.png"
    manifest = _series(tmp_path, successes=True)
    assert median_curves.main([str(manifest), "--reference-agent", "none", "--out", str(out)]) == 0
    assert _png_width(out) == 1600  # three panels of the 16 x 3.8 in figure at 100 dpi


def test_a_run_without_evaluations_is_named(tmp_path, capsys):
    with pytest.raises(SystemExit):
        median_curves.main([str(_series(tmp_path, missing=True)), "--out", str(tmp_path / "x.png")])
    assert "seed1" in capsys.readouterr().err
