"""uav: UAV path planning and control with reinforcement learning, in Rust.

- ``uav.make(id, **config)`` / ``gymnasium.make(id, **config)``: every task of the project
  as a Gymnasium environment (``uav.tasks()`` lists them; ``uav/Pendulum-v1`` is a drop-in
  for Gymnasium's ``Pendulum-v1``).
- ``uav.make_vec(id, num_envs, **config)``: N copies stepped inside Rust in one call.
- ``uav.Policy.load(path).act(obs)``: a policy trained by ``uav train`` or ``uav.train``.
- ``uav.train(task, algo, ...)``: the project's own training, writing the same run
  directory as ``uav train``.
- ``uav.dynamics``: the vehicle models. ``uav.planner``: the chapter-3 planners.
- Errors: ``uav.UavError`` and its subclasses, carrying the Rust message.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym

from . import _uav
from ._uav import (
    ActionError,
    ConfigError,
    DivergedError,
    FileError,
    InternalError,
    Policy,
    ScenarioError,
    StateError,
    UavError,
)
from .envs import UavEnv
from .training import Run, evaluate, resume, train
from .vector import VectorEnv
from . import dynamics, planner

__version__ = _uav.__version__

__all__ = [
    "ActionError",
    "ConfigError",
    "DivergedError",
    "FileError",
    "InternalError",
    "Policy",
    "Run",
    "ScenarioError",
    "StateError",
    "TaskInfo",
    "Trainable",
    "UavEnv",
    "UavError",
    "VectorEnv",
    "dynamics",
    "evaluate",
    "make",
    "make_vec",
    "planner",
    "resume",
    "tasks",
    "train",
    "trainables",
]


class TaskInfo(NamedTuple):
    """A registered task."""

    name: str
    gym_id: str
    max_episode_steps: int | None
    summary: str


def tasks() -> list[TaskInfo]:
    """Every task of the registry, in registry order."""
    return [TaskInfo(*t) for t in _uav.tasks()]


class Trainable(NamedTuple):
    """What :func:`train` accepts: a task, or a group of tasks trained side by side into
    one run directory (``members`` names them; empty for a task)."""

    name: str
    algos: list[str]
    tilt: bool
    members: list[str]


def trainables() -> list[Trainable]:
    """Every name :func:`train` accepts, the registry's tasks then its groups."""
    return [Trainable(*t) for t in _uav.trainables()]


def _resolve(id_or_name: str) -> TaskInfo:
    for t in tasks():
        if id_or_name in (t.name, t.gym_id):
            return t
    accepted = ", ".join(f"{t.name} ({t.gym_id})" for t in tasks())
    raise ConfigError(f"invalid value for `task`: {id_or_name!r} (accepted: {accepted})")


def make(id: str, **config: Any) -> UavEnv:
    """The environment ``id`` (Gymnasium id or task name) without Gymnasium's wrappers;
    keywords are ``seed``, ``action_scale`` and the task's config keys."""
    return UavEnv(_resolve(id).name, **config)


def make_vec(id: str, num_envs: int, **config: Any) -> VectorEnv:
    """``num_envs`` copies of ``id`` stepped in Rust; keywords as :func:`make`."""
    return VectorEnv(_resolve(id).name, num_envs, **config)


def _register() -> None:
    for t in tasks():
        if t.gym_id in gym.registry:
            continue
        gym.register(
            id=t.gym_id,
            entry_point="uav.envs:UavEnv",
            vector_entry_point="uav.vector:VectorEnv",
            kwargs={"task": t.name},
            # The tasks truncate their own episodes; the spec records the length for
            # libraries that read it.
            max_episode_steps=t.max_episode_steps,
        )


_register()
