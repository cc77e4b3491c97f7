"""Rust errors arrive as uav.UavError subclasses carrying the Rust message."""

from __future__ import annotations

import json

import numpy as np

import pytest

import uav


def test_hierarchy():
    for cls in (uav.ConfigError, uav.StateError, uav.FileError, uav.ActionError, uav.InternalError, uav.DivergedError):
        assert issubclass(cls, uav.UavError)
    assert issubclass(uav.ScenarioError, uav.ConfigError)
    assert issubclass(uav.UavError, Exception)
    assert uav.UavError.__module__ == "uav"


def test_unknown_task_names_the_accepted_ones():
    with pytest.raises(uav.ConfigError, match=r"pendulum \(uav/Pendulum-v1\)"):
        uav.make("uav/Nope-v0")
    with pytest.raises(uav.ConfigError, match=r"invalid value for `task`"):
        uav.UavEnv("nope")


def test_bad_state_is_a_state_error_with_the_rust_message():
    env = uav.make("uav/Pendulum-v1")
    with pytest.raises(uav.StateError, match=r"Pendulum takes \[theta_rad, theta_dot_rad_s\]"):
        env.reset(options={"state": [0.0, 1.0, 2.0]})
    with pytest.raises(uav.StateError, match="finite"):
        env.reset(options={"state": [np.nan, 0.0]})


def test_bad_action_is_an_action_error():
    env = uav.make("uav/Pendulum-v1")
    env.reset(seed=0)
    with pytest.raises(uav.ActionError, match="the action has 2 values, the action space 1"):
        env.step(np.zeros(2, dtype=np.float32))


def test_missing_policy_is_a_file_error(tmp_path):
    with pytest.raises(uav.FileError, match="nothing.json: No such file"):
        uav.Policy.load(str(tmp_path / "nothing"))
    (tmp_path / "policy.json").write_text("{not json")
    with pytest.raises(uav.FileError, match="policy.json"):
        uav.Policy.load(str(tmp_path))


def test_bad_training_config_is_a_config_error(tmp_path):
    with pytest.raises(uav.ConfigError, match="train.batch_size"):
        uav.train("pendulum", "td3", config={"train": {"batch_size": "big"}}, out=tmp_path / "r")
    with pytest.raises(uav.ConfigError, match="--algo"):
        uav.train("pendulum", "ppo", out=tmp_path / "r2")


def test_bad_scenario_is_a_scenario_error_naming_the_field():
    scenario = {
        "bounds": {"min": [0, 0, 0], "max": [100, 100, 50]},
        "start": [5, 5, 10],
        "goal": [95, 90, 30],
        "uav_radius": 0.5,
        "obstacles": [{"type": "sphere", "center": [30, 60, 20], "radius": -3}],
    }
    with pytest.raises(uav.ScenarioError, match=r"obstacles\[0\]\.radius"):
        uav.planner.fly(scenario)
    with pytest.raises(uav.ConfigError, match="planner"):
        uav.planner.fly("builtin:1", planner="nope")


def test_bad_model_parameter_is_a_config_error():
    with pytest.raises(uav.ConfigError, match="mass_kg"):
        uav.dynamics.Quadrotor(mass_kg=-1.0)
    with pytest.raises(uav.ConfigError, match="unknown field `mass`"):
        uav.dynamics.Quadrotor(mass=1.0)
    with pytest.raises(uav.StateError, match="expected 16"):
        uav.dynamics.Quadrotor().state = np.zeros(3)


def test_type_stubs_name_every_public_object_of_the_extension():
    import ast
    from pathlib import Path

    stub = Path(uav._uav.__file__).with_name("_uav.pyi")
    assert stub.is_file() and stub.with_name("py.typed").is_file()
    tree = ast.parse(stub.read_text())
    stubbed = {n.name for n in tree.body if isinstance(n, (ast.ClassDef, ast.FunctionDef))}
    stubbed |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    public = {n for n in dir(uav._uav) if not n.startswith("_")} | {"__version__"}
    assert public - {"SpaceSpec"} <= stubbed | {"__version__"}
    assert stubbed - {"SpaceSpec", "__version__"} <= public


def test_a_diverging_training_raises_and_is_marked_failed(tmp_path):
    out = tmp_path / "diverge"
    with pytest.raises(uav.DivergedError, match="diverged at step"):
        uav.train("pendulum", "td3", seed=0, steps=1000, out=out,
                  config={"td3.actor_lr": 1e30, "td3.critic_lr": 1e30, "train.learning_starts": 100})
    status = json.loads((out / "status.json").read_text())
    assert status["status"] == "failed" and "diverged" in status["reason"]
