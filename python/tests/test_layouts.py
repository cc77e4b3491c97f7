"""The Foxglove layouts that recordings carry name only what the recordings hold.

For every task (a tiny training, which logs its first episode in full), an evaluation and a
planner flight: each plot of the Foxglove layout beside `log.mcap` reads a topic the MCAP
file has and a field its messages carry, and the 3D panel shows topics the file has, as the
`mcap` reader gives them. (The Rerun blueprint inside `log.rrd` is checked the same way by
the Rust test `crates/uav-run/tests/recording_layouts.rs`, which decodes the file.)
"""

from __future__ import annotations

import json
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

import uav
from conftest import run_uav

TINY = [
    "train.total_steps=300",
    "train.learning_starts=100",
    "train.eval_every=300",
    "train.eval_episodes=1",
    "log.trajectory_every=1",
]
TINY_TILT = ["tilt.demo_episodes=4", "tilt.bc.epochs=5", "tilt.warmup_episodes=1", "tilt.warmup_updates=20",
             "tilt.transfer.max_episodes=2"]


def mcap_fields(path: Path) -> dict[str, set[str]]:
    fields: dict[str, set[str]] = {}
    with open(path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages():
            seen = fields.setdefault(channel.topic, set())
            if channel.topic in ("/metrics", "/train/episodes"):
                seen.update(json.loads(message.data))
    return fields


def check_foxglove(mcap: Path) -> None:
    layout_path = mcap.with_name(mcap.stem + ".foxglove-layout.json")
    assert layout_path.is_file(), f"no Foxglove layout beside {mcap}"
    layout = json.loads(layout_path.read_text())
    fields = mcap_fields(mcap)
    panels = layout["configById"]
    scene = panels["3D!scene"]
    assert scene["followTf"] == "world"
    for topic in scene["topics"]:
        assert topic in fields, f"{layout_path}: the 3D panel shows {topic}, which {mcap} does not have"
    paths = [p["value"] for pid, panel in panels.items() if pid.startswith("Plot!") for p in panel["paths"]]
    assert paths, f"{layout_path}: no plots"
    for value in paths:
        topic, field = value.rsplit(".", 1)
        assert topic in fields, f"{layout_path}: {value} reads {topic}, which {mcap} does not have"
        assert field in fields[topic], f"{layout_path}: {value}: no message on {topic} has {field}"

    def placed(node) -> list[str]:
        return [node] if isinstance(node, str) else placed(node["first"]) + placed(node["second"])

    assert sorted(placed(layout["layout"])) == sorted(panels), f"{layout_path}: panels outside the mosaic"


def check_dir(root: Path) -> int:
    logs = sorted(root.rglob("*.mcap"))
    assert logs, f"no recording under {root}"
    for mcap in logs:
        check_foxglove(mcap)
    return len(logs)


TRAINABLES = uav.trainables()


@pytest.mark.parametrize("trainable", TRAINABLES, ids=[t.name for t in TRAINABLES])
def test_training_recordings_carry_layouts_of_what_they_hold(tmp_path, uav_bin, trainable):
    if not uav_bin:
        pytest.skip("the uav command is not built (the test command builds it)")
    args = ["train", trainable.name, "--seed", "2", "--quiet", "--out", str(tmp_path / "run")]
    for s in TINY + (TINY_TILT if trainable.tilt else []):
        args += ["--set", s]
    run_uav(uav_bin, *args)
    assert check_dir(tmp_path / "run") > 0


def test_evaluation_and_flight_recordings_carry_layouts(tmp_path, uav_bin):
    if not uav_bin:
        pytest.skip("the uav command is not built (the test command builds it)")
    run = tmp_path / "pf"
    run_uav(uav_bin, "train", "path-following", "--seed", "1", "--quiet", "--out", str(run),
            *[a for s in TINY for a in ("--set", s)])
    run_uav(uav_bin, "eval", str(run), "--scenario", "curve", "--episodes", "2", "--seed", "0")
    check_dir(run / "eval")
    # The task's own plots, no automatic ones: its cross-track error is a plot of its own.
    layout = json.loads((run / "eval" / "curve" / "log.foxglove-layout.json").read_text())
    plots = [[p["value"] for p in v["paths"]] for k, v in layout["configById"].items() if k.startswith("Plot!")]
    assert ["/metrics.cross_track_m"] in plots
    out = run_uav(uav_bin, "view", str(run / "eval" / "curve"), "--foxglove-layout").stdout.split()
    assert out == [str(run / "eval" / "curve" / "log.mcap"), str(run / "eval" / "curve" / "log.foxglove-layout.json")]

    flight = tmp_path / "flight"
    run_uav(uav_bin, "plan", "--scenario", "random:sparse:3", "--planner", "astar", "--out", str(flight))
    check_dir(flight)


def test_view_foxglove_layout_refuses_what_has_none(tmp_path, uav_bin):
    if not uav_bin:
        pytest.skip("the uav command is not built (the test command builds it)")
    cases = {
        tmp_path: "holds no MCAP log",
        tmp_path / "missing": "does not exist",
    }
    (tmp_path / "config.toml").write_text("")
    cases[tmp_path / "config.toml"] = "is not an MCAP log"
    for target, says in cases.items():
        p = subprocess.run([uav_bin, "view", str(target), "--foxglove-layout"], capture_output=True, text=True)
        assert p.returncode == 2, p
        assert str(target) in p.stderr and says in p.stderr, p.stderr
