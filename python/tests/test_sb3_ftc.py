"""uav.sb3_ftc: Stable-Baselines3's SAC on the FTC tasks, measured with the same figures as
``uav eval`` gives the project's agents."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import uav
from conftest import tiny_ftc_lat
from uav import _uav
from uav.sb3_ftc import agent_steps, evaluate, scenario_config

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

# A short episode and no learning: what is checked is the plumbing, not SB3.
SHORT = {"episode_steps": 300, "action_repeat": 1}


def test_scenarios_are_read_as_uav_eval_reads_them():
    cfg = scenario_config({"faults": {"time_s": 5.0}}, "loe")
    assert cfg["faults"] == {"time_s": 5.0, "mode": "loe", "custom": []}
    assert cfg["reference"] == {"profile": "evaluation"}
    custom = scenario_config({}, "rudder:stuck=2.03+aileron:loe=0.5")["faults"]
    assert custom["mode"] == "custom"
    assert custom["custom"] == [
        {"actuator": "rudder", "kind": "stuck", "value": 2.03},
        {"actuator": "aileron", "kind": "loss-of-effectiveness", "value": 0.5},
    ]
    with pytest.raises(_uav.ConfigError, match="ACTUATOR:loe=E"):
        scenario_config({}, "rudder:wobble=1")
    # A budget in episodes is counted in the agent's steps: the model's over the repeat.
    assert agent_steps({}) == 250
    assert agent_steps({"episode_steps": 300, "action_repeat": 4}) == 75
    assert agent_steps({"episode_steps": 1000, "action_repeat": 1}) == 1000


def test_the_figures_are_those_uav_eval_reports_for_the_same_policy(tmp_path):
    run = tiny_ftc_lat(tmp_path / "lat", episodes=2)
    policy = run.load_policy()
    cfg = tomllib.loads((run.run_dir / "config.toml").read_text())["ftc"]
    mine = evaluate(policy.act, "lat", "none", cfg)
    theirs = uav.evaluate(run.run_dir, episodes=1)
    metrics = {m["name"]: m["mean"] for m in theirs["metrics"]}
    for ch in ("psi", "phi"):
        assert mine[ch]["rmse"] == pytest.approx(metrics[f"rmse_{ch}_deg"], rel=1e-12)
        assert mine[ch]["rmse_late"] == pytest.approx(metrics[f"rmse_late_{ch}_deg"], rel=1e-12)
        assert mine[ch]["max_error"] == pytest.approx(metrics[f"max_error_{ch}_deg"], rel=1e-12)
        assert mine[ch]["max_after_fault"] == pytest.approx(metrics[f"max_transient_{ch}_deg"], rel=1e-12)
        # The transient's largest error lies within the episode's.
        assert 0.0 <= mine[ch]["max_after_fault"] <= mine[ch]["max_error"] + 1e-12


def test_the_command_trains_flies_and_reuses_its_model(tmp_path):
    args = [sys.executable, "-m", "uav.sb3_ftc", "--seeds", "0", "--episodes", "1", "--axes", "lon",
            "--scenarios", "none,loe", "--config", json.dumps(SHORT), "--out", str(tmp_path)]
    first = subprocess.run(args, capture_output=True, text=True, timeout=600)
    assert first.returncode == 0, first.stderr
    report = json.loads(first.stdout)
    (run,) = report["runs"]
    assert run["steps"] == 300 and run["axis"] == "lon" and len(run["returns"]) == 1
    assert set(run["figures"]) == {"none", "loe"}
    h = run["figures"]["loe"]["h"]
    assert h["unit"] == "m" and np.isfinite(h["rmse"]) and isinstance(h["recovered"], bool)
    stored = json.loads((tmp_path / "sb3_sac_lon_0.json").read_text())
    assert stored["figures"] == run["figures"] and (tmp_path / "sb3_sac_lon_0.zip").is_file()
    # Asked again with one more scenario, it flies the saved model instead of training.
    again = subprocess.run(args[:-5] + ["none,loe,rudder-stuck", "--config", json.dumps(SHORT), "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    (run2,) = json.loads(again.stdout)["runs"]
    assert run2["wall_s"] == run["wall_s"] and run2["figures"]["loe"] == run["figures"]["loe"]
    assert "rudder-stuck" in run2["figures"]


def test_bad_arguments_exit_2_naming_them(tmp_path):
    for bad, needle in [(["--axes", "yaw"], "axis"), (["--episodes", "0"], "--episodes"),
                        (["--config", "[1]"], "JSON object")]:
        out = subprocess.run([sys.executable, "-m", "uav.sb3_ftc", "--out", str(tmp_path), *bad],
                             capture_output=True, text=True, timeout=120)
        assert out.returncode == 2 and needle in out.stderr, out.stderr


def test_reproduce_puts_the_peer_beside_ours(tmp_path, uav_bin):
    if not uav_bin:
        pytest.skip("no uav binary (set UAV_BIN)")
    out = tmp_path / "fig"
    args = [uav_bin, "reproduce", "fig-5.3", "--seeds", "0", "--episodes", "1", "--peer", "sb3", "--out", str(out)]
    for kv in ("ftc.episode_steps=300", "train.learning_starts=100", "train.eval_every=0", "train.eval_episodes=1"):
        args += ["--set", kv]
    env = {**os.environ, "UAV_PYTHON": sys.executable}
    p = subprocess.run(args, capture_output=True, text=True, env=env, timeout=1200)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "sb3-sac: not run" not in p.stdout and "sb3-sac seed 0 lat: trained in" in p.stdout, p.stdout
    rows = [l for l in (out / "fig-5.3-summary.csv").read_text().splitlines() if ",sb3-sac,0," in l]
    # Every scenario (4) and channel (3) has the peer's row.
    assert len(rows) == 12, rows
    for f in ("sb3_sac_lon_0.json", "sb3_sac_lat_0.json", "sb3_sac_lon_0.zip", "sb3_sac_lat_0.zip"):
        assert (out / "sb3" / f).is_file(), f
    # The peer trained on the thesis-literal setting, as the sac-thesis runs did.
    lat = json.loads((out / "sb3" / "sb3_sac_lat_0.json").read_text())
    assert lat["config"]["action_repeat"] == 1 and lat["steps"] == 300
    # A second run reuses the peer's models and figures.
    again = subprocess.run(args, capture_output=True, text=True, env=env, timeout=600)
    assert again.returncode == 0 and "training 300 steps" not in again.stderr, again.stderr
    # Without the Python extra the row says why instead of failing the reproduction.
    env["UAV_PYTHON"] = str(tmp_path / "no-such-python")
    bare = subprocess.run(args, capture_output=True, text=True, env=env, timeout=600)
    assert bare.returncode == 0 and "sb3-sac: " in bare.stdout and "cannot import" in bare.stdout, bare.stdout
