"""One task of the registry as a Gymnasium environment, stepped in Rust."""

from __future__ import annotations

import json
import os
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np

from . import _uav

__all__ = ["UavEnv", "space_from_spec"]


def space_from_spec(spec: tuple) -> gym.Space:
    """A Gymnasium space from the extension's ``("box", low, high)`` or ``("discrete", n)``."""
    if spec[0] == "box":
        low = np.asarray(spec[1], dtype=np.float32)
        high = np.asarray(spec[2], dtype=np.float32)
        return gym.spaces.Box(low=low, high=high, dtype=np.float32)
    return gym.spaces.Discrete(int(spec[1]))


def _fresh_seed() -> int:
    # An unseeded environment draws its stream from the OS, as Gymnasium's do.
    return int.from_bytes(os.urandom(8), "little")


class UavEnv(gym.Env):
    """A task of the uav project (``uav.tasks()`` lists them) with Gymnasium's API.

    ``task`` is the task's name (``"pendulum"``) or Gymnasium id (``"uav/Pendulum-v1"``);
    every other keyword is a key of the task's config, passed to Rust as JSON.

    ``action_scale="physical"`` (the default) shows the task's physical action range (for
    Pendulum ``[-2, 2]`` N·m, as Gymnasium's Pendulum-v1), so the environment is a drop-in
    for Gymnasium's; ``"normalized"`` shows ``[-1, 1]``, the range the project's own
    policies output (``Policy.act``; ``Policy.act_physical`` gives the physical range).

    ``reset(seed=..., options={"state": [...]})`` starts from exactly that simulator state
    (the layout of ``state()``); ``seed`` reseeds the task's own generator.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        task: str,
        render_mode: str | None = None,
        seed: int | None = None,
        action_scale: str = "physical",
        **config: Any,
    ) -> None:
        if render_mode is not None:
            raise _uav.ConfigError(
                f"invalid value for `render_mode`: {render_mode!r} (accepted: None; "
                "the tasks log telemetry through the uav command instead)"
            )
        self.render_mode = None
        self._core = _uav.EnvCore(
            task, json.dumps(config), _fresh_seed() if seed is None else int(seed), action_scale
        )
        self.task = self._core.name
        self.config = dict(config)
        self.observation_space = space_from_spec(self._core.observation_space())
        self.action_space = space_from_spec(self._core.action_space())

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        super().reset(seed=seed)
        state = None
        if options:
            unknown = set(options) - {"state"}
            if unknown:
                raise _uav.ConfigError(
                    f"invalid reset option(s) {sorted(unknown)} (accepted: 'state')"
                )
            if options.get("state") is not None:
                state = [float(v) for v in np.asarray(options["state"], dtype=np.float64).ravel()]
        return self._core.reset(seed, state)

    def step(self, action: Any) -> tuple[Any, SupportsFloat, bool, bool, dict[str, Any]]:
        return self._core.step(action)

    def state(self) -> np.ndarray:
        """The full simulator state (float64), what ``options={"state": ...}`` accepts."""
        return self._core.state()

    def task_action(self, action: Any) -> np.ndarray:
        """The task's own action in ``[-1, 1]`` that ``action`` maps to."""
        return self._core.task_action(action)

    def __repr__(self) -> str:
        return f"UavEnv(task={self.task!r})"
