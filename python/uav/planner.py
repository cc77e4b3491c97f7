"""The chapter-3 planners: fly a scenario and get the path and its metrics."""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any, Mapping, NamedTuple

import numpy as np

from . import _uav

__all__ = ["Flight", "fly", "train"]


class Flight(NamedTuple):
    """A flown scenario: the positions (``(steps + 1, 3)``, m) and the metrics
    (``success``, ``collided``, ``timed_out``, ``path_length_m``, ``min_clearance_m``,
    ``steps``, ``mean_decision_us``, ``planner``)."""

    path: np.ndarray
    metrics: dict[str, Any]


def fly(
    scenario: str | os.PathLike | Mapping[str, Any],
    planner: str = "astar",
    policy: str | os.PathLike | None = None,
) -> Flight:
    """Flies ``scenario`` — a JSON file's path, ``"builtin:N"``, ``"random:SEED"``, or the
    scenario itself as a dict — with ``planner`` (``astar``, ``apf``, ``qlearning``,
    ``pedestrian``; the learned ones need ``policy``, a run directory of
    :func:`train`)."""
    pol = None if policy is None else str(policy)
    if isinstance(scenario, Mapping):
        path, metrics = _uav.fly_scenario(None, json.dumps(scenario), planner, pol)
    else:
        path, metrics = _uav.fly_scenario(str(scenario), None, planner, pol)
    return Flight(path, metrics)


def train(
    reward: str = "pedestrian",
    episodes_per_phase: int | None = None,
    seed: int = 0,
    out: str | Path | None = None,
    force: bool = False,
    curriculum: str = "thesis",
) -> dict[str, Any]:
    """Trains a Q-learning planner (``reward`` ``basic`` or ``pedestrian``) as
    ``uav train planner`` does; returns its summary (``run_dir`` among it).
    ``curriculum`` is ``thesis`` (the thesis's phases) or ``families`` (those, then
    phases on sparse, dense and city worlds)."""
    return _uav.train_planner(reward, episodes_per_phase, seed, None if out is None else str(out), force, curriculum)
