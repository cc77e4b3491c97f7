"""uav.planner: a flown scenario's path and metrics."""

from __future__ import annotations

import json

import numpy as np
import pytest

import uav

SCENARIO = {
    "bounds": {"min": [0, 0, 0], "max": [60, 60, 30]},
    "start": [5, 5, 10],
    "goal": [50, 45, 15],
    "uav_radius": 0.5,
    "obstacles": [{"type": "box", "center": [30, 30, 15], "half_extents": [4, 4, 15]}],
}


def check_flight(flight, start):
    path, m = flight
    assert path.shape == (m["steps"] + 1, 3) and path.dtype == np.float64
    np.testing.assert_array_equal(path[0], start)
    seg = np.linalg.norm(np.diff(path, axis=0), axis=1).sum()
    assert abs(seg - m["path_length_m"]) < 1e-9


def test_astar_flies_a_dict_scenario_around_the_box():
    flight = uav.planner.fly(SCENARIO, planner="astar")
    assert flight.metrics["success"] and not flight.metrics["collided"]
    assert flight.metrics["planner"] == "astar"
    check_flight(flight, SCENARIO["start"])
    # The straight line crosses the box; the path goes around it.
    straight = np.linalg.norm(np.subtract(SCENARIO["goal"], SCENARIO["start"]))
    assert flight.metrics["path_length_m"] > straight
    assert flight.metrics["min_clearance_m"] > 0


def test_file_and_builtin_scenarios(tmp_path):
    f = tmp_path / "s.json"
    f.write_text(json.dumps(SCENARIO))
    a = uav.planner.fly(f, planner="apf")
    b = uav.planner.fly(SCENARIO, planner="apf")
    np.testing.assert_array_equal(a.path, b.path)
    builtin = uav.planner.fly("builtin:1")
    assert builtin.metrics["success"]


def test_trained_planner_flies(tmp_path):
    run = uav.planner.train("basic", episodes_per_phase=300, seed=1, out=tmp_path / "p")
    assert (tmp_path / "p" / "qtable.bin").is_file() and run["episodes"] > 0
    flight = uav.planner.fly("builtin:1", planner="qlearning", policy=tmp_path / "p")
    check_flight(flight, flight.path[0])
    assert flight.metrics["planner"]


def test_family_worlds_and_the_guided_planner(tmp_path):
    run = uav.planner.train("pedestrian", episodes_per_phase=200, seed=2, out=tmp_path / "p", curriculum="families")
    assert run["episodes"] == 6 * 200
    guided = uav.planner.fly("random:city:3", planner="guided", policy=tmp_path / "p")
    assert guided.metrics["planner"] == "guided"
    assert guided.metrics["collision"] in (None, "moving")
    check_flight(guided, guided.path[0])
    # The same world by name, twice, is the same world; the printed decision is selectable.
    a = uav.planner.fly("random:city:3", planner="astar")
    b = uav.planner.fly("random:city:3", planner="astar")
    np.testing.assert_array_equal(a.path, b.path)
    thesis = uav.planner.fly("random:city:3", planner="pedestrian-thesis", policy=tmp_path / "p")
    assert thesis.metrics["planner"] == "pedestrian-thesis"


def test_bad_family_and_curriculum_are_named(tmp_path):
    with pytest.raises(uav.ConfigError, match="random:FAMILY:SEED"):
        uav.planner.fly("random:town:1", planner="astar")
    with pytest.raises(uav.ConfigError, match="--curriculum"):
        uav.planner.train("basic", episodes_per_phase=10, out=tmp_path / "q", curriculum="hard")
