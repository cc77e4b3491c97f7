"""Shared fixtures of the Python suite (run against the installed wheel)."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def uav_bin() -> str | None:
    """The `uav` command of the same checkout, when the test command built it."""
    path = os.environ.get("UAV_BIN")
    if path and Path(path).is_file():
        return path
    return shutil.which("uav")


def run_uav(uav_bin: str, *args: str) -> subprocess.CompletedProcess:
    """Runs `uav ARGS`, failing the test with its output when it fails."""
    p = subprocess.run([uav_bin, *args], capture_output=True, text=True)
    assert p.returncode == 0, f"uav {' '.join(args)} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return p


def tiny_ftc_lat(out: Path, episodes: int = 1):
    """A lateral FTC agent of `episodes` 300-step episodes (15 s) trained into `out`: enough
    to check plumbing, not learning."""
    import uav

    return uav.train(
        "ftc-lat",
        "sac",
        seed=0,
        episodes=episodes,
        config={"ftc.episode_steps": 300, "train.learning_starts": 100, "train.eval_every": 0,
                "train.eval_episodes": 1, "train.checkpoint_every": 0},
        out=out,
    )
