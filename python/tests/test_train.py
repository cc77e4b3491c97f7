"""uav.train: the same run directory as `uav train`, the GIL released, Ctrl-C handled."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import uav
from conftest import run_uav, tiny_ftc_lat
from test_policy import TINY, TINY_CONFIG


def test_train_returns_the_run_and_writes_its_directory(tmp_path):
    run = uav.train("pendulum", "td3", seed=1, steps=600, config=TINY_CONFIG, out=tmp_path / "r")
    assert isinstance(run, uav.Run) and run.complete and run.steps == 600
    for name in ("config.toml", "status.json", "metrics.csv", "evaluations.csv", "policy.safetensors", "policy.json"):
        assert (run.run_dir / name).is_file(), name
    assert run.status == {"status": "complete", "step": 600}
    m = run.metrics
    assert list(m["episode"]) == [0.0, 1.0, 2.0]  # 200-step episodes
    assert np.all(m["length"] == 200)
    assert run.final_mean_return == pytest.approx(run.evaluations["mean_return"][-1])
    assert run.load_policy().meta["algorithm"] == "td3"
    # Dotted keys work as nested ones, and the resolved config records them.
    run2 = uav.train(
        "pendulum", "td3", seed=1, steps=600, config={"train.learning_starts": 200, "train.eval_every": 600,
                                                      "train.eval_episodes": 1, "train.checkpoint_every": 600},
        out=tmp_path / "r2",
    )
    assert (run2.run_dir / "policy.safetensors").read_bytes() == (run.run_dir / "policy.safetensors").read_bytes()
    with pytest.raises(uav.ConfigError, match="already exists"):
        uav.train("pendulum", "td3", seed=1, steps=600, config=TINY_CONFIG, out=tmp_path / "r")
    assert uav.evaluate(run.run_dir, episodes=2, seed=5)["episodes"] == 2


def test_same_bytes_as_the_command_line(tmp_path, uav_bin):
    if not uav_bin:
        pytest.skip("the uav command is not built (the test command builds it)")
    cli = tmp_path / "cli"
    run_uav(uav_bin, "train", "pendulum", "--algo", "sac", "--seed", "2", "--out", str(cli), *TINY)
    py = uav.train("pendulum", "sac", seed=2, steps=600, config=TINY_CONFIG, out=tmp_path / "py").run_dir
    for name in ("policy.safetensors", "policy.json", "metrics.csv", "evaluations.csv", "status.json"):
        assert (py / name).read_bytes() == (cli / name).read_bytes(), name
    # config.toml differs only in nothing: the same resolved config.
    assert (py / "config.toml").read_text() == (cli / "config.toml").read_text()
    ckpts = sorted(p.name for p in (cli / "checkpoints").iterdir())
    assert ckpts == sorted(p.name for p in (py / "checkpoints").iterdir())


def test_training_releases_the_gil(tmp_path):
    result = {}

    def work():
        result["run"] = uav.train(
            "pendulum", "td3", seed=0, steps=1500,
            config={"train": {"learning_starts": 100, "eval_every": 1500, "eval_episodes": 1}},
            out=tmp_path / "gil",
        )

    t = threading.Thread(target=work)
    t.start()
    ticks = 0
    while t.is_alive():
        ticks += 1
        time.sleep(0.0005)
    t.join()
    assert result["run"].complete
    # With the GIL held for the whole run this loop could not have run during it.
    assert ticks > 200, ticks


CHILD = textwrap.dedent(
    """
    import os, signal, sys, time
    # A process started in the background by a non-interactive shell inherits SIGINT
    # ignored, and Python then installs no handler: Ctrl-C is what this test is about.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    import uav
    try:
        uav.train("pendulum", "td3", seed=0, steps=10_000_000, out=sys.argv[1],
                  config={"train": {"learning_starts": 100, "eval_every": 0, "checkpoint_every": 0}})
    except KeyboardInterrupt as e:
        print("INTERRUPTED", e.run.steps, e.run.complete, flush=True)
        # Python's own SIGINT handler is back: Ctrl-C raises KeyboardInterrupt again.
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except KeyboardInterrupt:
            print("PYTHON_HANDLER_BACK", flush=True)
        # The interruption belonged to that run alone: another one trains to its end.
        second = uav.train("pendulum", "td3", seed=1, steps=600, out=sys.argv[1] + "-2",
                           config={"train": {"learning_starts": 100, "eval_every": 600, "eval_episodes": 1}})
        print("SECOND_RUN", second.complete, second.steps, flush=True)
        sys.exit(3)
    sys.exit(0)
    """
)


def test_ctrl_c_stops_with_a_checkpoint(tmp_path):
    out = tmp_path / "run"
    child = subprocess.Popen([sys.executable, "-c", CHILD, str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.time() + 60
        while time.time() < deadline:
            if (out / "status.json").is_file():
                break
            time.sleep(0.05)
        else:
            pytest.fail("training never started: " + child.stderr.read())
        # Well past learning_starts, so the updates are running when the signal comes.
        time.sleep(3)
        child.send_signal(signal.SIGINT)
        stdout, stderr = child.communicate(timeout=60)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == 3, stdout + stderr
    words = stdout.split()
    assert words[0] == "INTERRUPTED" and words[2] == "False", stdout
    steps = int(words[1])
    assert "PYTHON_HANDLER_BACK" in stdout and "SECOND_RUN True 600" in stdout, stdout
    second = json.loads((tmp_path / "run-2" / "status.json").read_text())
    assert second == {"status": "complete", "step": 600}
    status = json.loads((out / "status.json").read_text())
    assert status == {"status": "interrupted", "step": steps}
    latest = (out / "checkpoints" / "latest").read_text().strip()
    assert latest == f"step_{steps:010d}.ckpt"
    assert (out / "checkpoints" / latest).is_file()
    assert (out / "policy.safetensors").is_file()


def test_evaluate_takes_the_task_scenario(tmp_path):
    run = tiny_ftc_lat(tmp_path / "lat")
    fixed = uav.evaluate(run.run_dir, episodes=2, seed=1000000, scenario="loe")
    drawn = uav.evaluate(run.run_dir, episodes=2, seed=1000000, scenario="loe@random")
    assert (fixed["scenario"], drawn["scenario"]) == ("loe", "loe@random")
    # The evaluation references are the same every episode; drawn ones are not.
    assert fixed["returns"][0] == fixed["returns"][1]
    assert drawn["returns"][0] != drawn["returns"][1]
    assert drawn == uav.evaluate(run.run_dir, episodes=2, seed=1000000, scenario="loe@random")
    # The defaults are the command's: the task's one episode, and 20 drawn ones from 1e6.
    assert uav.evaluate(run.run_dir, scenario="loe")["episodes"] == 1
    held_out = uav.evaluate(run.run_dir, scenario="loe@random")
    assert (held_out["episodes"], held_out["seed"]) == (20, 1000000)
    assert held_out["returns"][:2] == drawn["returns"]
    with pytest.raises(uav.ConfigError, match="references"):
        uav.evaluate(run.run_dir, episodes=1, scenario="loe@wild")
