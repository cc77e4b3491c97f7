"""uav.tune: the sweep grid through Ray Tune on a local Ray instance gives the same runs as
``uav sweep``."""

from __future__ import annotations

import faulthandler
from pathlib import Path

import pytest

from conftest import run_uav

ray = pytest.importorskip("ray")

import uav.tune  # noqa: E402

GRID = {"train.batch_size": [16, 32], "train.learning_starts": [200], "train.eval_every": [400]}


def test_names_follow_uav_sweep():
    points = uav.tune.grid_points(GRID)
    assert len(points) == 2
    assert uav.tune.run_dir_name(points[1], 3) == "train.batch_size=32__train.learning_starts=200__train.eval_every=400__seed3"
    assert uav.tune.run_dir_name([("td3.actor_hidden", [64, 64])], 0) == "td3.actor_hidden=_64__64___seed0"
    assert uav.tune.run_dir_name([], 1) == "default__seed1"


def test_ray_tune_runs_the_sweep_grid_like_uav_sweep(tmp_path: Path, uav_bin):
    if uav_bin is None:
        pytest.skip("needs the uav binary of this checkout (UAV_BIN)")
    local = tmp_path / "local"
    run_uav(
        uav_bin, "sweep", "--task", "pendulum", "--algo", "ddpg", "--seeds", "0..2", "--steps", "800",
        "--set", "train.batch_size=16,32", "--set", "train.learning_starts=200", "--set", "train.eval_every=400",
        "--jobs", "2", "--out", str(local), "--quiet",
    )
    # A Ray that never comes up ends the suite with every thread's traceback instead of hanging.
    faulthandler.dump_traceback_later(300, exit=True)
    try:
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
        rows = uav.tune.run("pendulum", "ddpg", seeds=[0, 1], grid=GRID, storage=tmp_path / "tune", steps=800)
    finally:
        ray.shutdown()
        faulthandler.cancel_dump_traceback_later()
    assert len(rows) == 4
    for row in rows:
        mine = Path(row["run_dir"])
        theirs = local / mine.name
        for f in ("policy.safetensors", "metrics.csv", "evaluations.csv", "config.toml"):
            assert (mine / f).read_bytes() == (theirs / f).read_bytes(), f"{mine.name}/{f}"
        # Tune saw every evaluation of the run: at steps 400 and 800.
        assert [e["step"] for e in row["evaluations"]] == [400, 800]
        assert row["final_mean_return"] == row["evaluations"][-1]["mean_return"]
