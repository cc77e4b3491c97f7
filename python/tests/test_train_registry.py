"""uav.train and `uav train` write the same run directory, byte for byte, for everything
the registry trains: every task (landing by TILT) and every group (ftc's two agents).

The two recordings are the exception, and are compared by content: an MCAP file's summary
lists its schemas and channels in the order of a hash map of the `mcap` crate (a random
order per process), and a Rerun recording carries a random recording id, time-based chunk
ids, random blueprint ids and rows batched into chunks by a clock. Two runs of the command
itself differ the same way.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest
from mcap.reader import make_reader

import uav
from conftest import run_uav

TRAINABLES = uav.trainables()

# A few hundred steps with a checkpoint and an evaluation, whatever the task.
TINY = {
    "train.total_steps": 300,
    "train.learning_starts": 100,
    "train.eval_every": 300,
    "train.eval_episodes": 1,
    "train.checkpoint_every": 150,
}
# TILT's stages, each a second or two.
TINY_TILT = {
    "tilt.demo_episodes": 4,
    "tilt.bc.epochs": 5,
    "tilt.warmup_episodes": 1,
    "tilt.warmup_updates": 20,
    "tilt.transfer.max_episodes": 2,
}


RECORDINGS = (".mcap", ".rrd")
# Wall-clock times: the one file besides the recordings that differs between two runs.
TIMINGS = ("timing.json",)


def tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def mcap_content(path: Path) -> tuple:
    """Every message in file order, every schema and channel, and the metadata."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        messages = [
            (c.topic, s.name if s else None, m.log_time, m.publish_time, m.sequence, m.data)
            for s, c, m in reader.iter_messages(log_time_order=False)
        ]
        summary = reader.get_summary()
        schemas = sorted((s.id, s.name, s.encoding, s.data) for s in summary.schemas.values())
        channels = sorted((c.id, c.topic, c.schema_id, c.message_encoding) for c in summary.channels.values())
        metadata = [(m.name, dict(m.metadata)) for m in reader.iter_metadata()]
    return messages, schemas, channels, metadata


def rrd_content(path: Path) -> set[str]:
    """The entities and components of a Rerun recording, as Rerun's own listing gives them
    (how rows fall into chunks depends on the batcher's clock, so rows are not compared)."""
    rerun = Path(sys.executable).parent / "rerun"
    if not rerun.is_file():
        pytest.skip("the rerun command of rerun-sdk is not installed beside this Python")
    text = subprocess.run([str(rerun), "rrd", "print", "-v", str(path)], capture_output=True, text=True, check=True).stdout
    text = re.sub(r"[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}", "uuid", text)
    return {m.group(1) for m in re.finditer(r"^Chunk\(\S+\) with \d+ rows \([^)]*\) - (.*)$", text, re.M)}


def test_the_registry_lists_tasks_then_groups():
    names = [t.name for t in TRAINABLES]
    assert names[: len(uav.tasks())] == [t.name for t in uav.tasks()]
    groups = [t for t in TRAINABLES if t.members]
    assert groups and all(set(g.members) <= set(names) for g in groups)
    assert [t.name for t in TRAINABLES if t.tilt] == ["landing"]


@pytest.mark.parametrize("trainable", TRAINABLES, ids=[t.name for t in TRAINABLES])
def test_same_run_directory_as_the_command_line(tmp_path, uav_bin, trainable):
    if not uav_bin:
        pytest.skip("the uav command is not built (the test command builds it)")
    sets = dict(TINY, **(TINY_TILT if trainable.tilt else {}))
    cli, py = tmp_path / "cli", tmp_path / "py"
    args = ["train", trainable.name, "--seed", "3", "--quiet", "--out", str(cli)]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    run_uav(uav_bin, *args)
    run = uav.train(trainable.name, seed=3, config=sets, out=py)
    assert run.complete
    a, b = tree(cli), tree(py)
    assert sorted(a) == sorted(b)
    assert "run.json" in a
    # A group keeps one config per member, in the member's directory.
    configs = [k for k in a if k.endswith("config.toml")]
    assert ("config.toml" in configs) == (not trainable.members), configs
    # A group's members each have their own policy, and so do TILT's three stages (the
    # top-level one is the last stage's); any other task has one.
    policies = [k for k in a if k.endswith("policy.safetensors")]
    expected = len(trainable.members) if trainable.members else (4 if trainable.tilt else 1)
    assert len(policies) == expected, policies
    differ = [k for k in a if a[k] != b[k] and not k.endswith(RECORDINGS + TIMINGS)]
    assert differ == [], differ
    recordings = [k for k in a if k.endswith(RECORDINGS)]
    assert recordings, "training writes its recordings"
    for k in recordings:
        content = mcap_content if k.endswith(".mcap") else rrd_content
        mine = content(cli / k)
        assert mine and mine == content(py / k), k
