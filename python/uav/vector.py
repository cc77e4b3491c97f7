"""N copies of a task stepped inside Rust in one call, as a Gymnasium vector environment."""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv as _GymVectorEnv
from gymnasium.vector.utils import batch_space

from . import _uav
from .envs import _fresh_seed, space_from_spec

__all__ = ["VectorEnv"]


class VectorEnv(_GymVectorEnv):
    """``num_envs`` copies of ``task``, stepped in Rust with the GIL released.

    Observations come back as one ``(num_envs, obs_dim)`` float32 array that the tasks
    wrote into directly; rewards as float64, the flags as bool arrays. Episodes restart
    as Gymnasium's default ``AutoresetMode.NEXT_STEP``: the step after an episode ends
    resets that copy, returning its first observation with reward 0.

    ``autoreset_mode=AutoresetMode.SAME_STEP`` resets a copy in the step that ends its
    episode instead, with its last observation and info in ``info["final_obs"]`` and
    ``info["final_info"]``, as Gymnasium's own vector environments do in that mode.

    ``reset(seed=s)`` seeds copy ``i`` with ``s + i``; ``options={"state": states}`` (one
    row per copy) starts every copy from an exact state.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        task: str,
        num_envs: int,
        seed: int | None = None,
        action_scale: str = "physical",
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        **config: Any,
    ) -> None:
        mode = AutoresetMode(autoreset_mode)
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise _uav.ConfigError(
                f"invalid value for `autoreset_mode`: {mode} (accepted: NEXT_STEP, SAME_STEP)"
            )
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self._same_step = mode == AutoresetMode.SAME_STEP
        if render_mode is not None:
            raise _uav.ConfigError(
                f"invalid value for `render_mode`: {render_mode!r} (accepted: None)"
            )
        self.render_mode = None
        # gymnasium.make_vec passes the registered episode length; the tasks truncate
        # their own episodes at exactly that length.
        steps = config.pop("max_episode_steps", None)
        own = next((t[2] for t in _uav.tasks() if task in (t[0], t[1])), None)
        if steps is not None and steps != own:
            raise _uav.ConfigError(
                f"invalid value for `max_episode_steps`: {steps} (accepted: {own}, the task's own)"
            )
        self._core = _uav.VectorCore(
            task,
            int(num_envs),
            json.dumps(config),
            _fresh_seed() if seed is None else int(seed),
            action_scale,
            self._same_step,
        )
        self.num_envs = int(num_envs)
        self.single_observation_space = space_from_spec(self._core.observation_space())
        self.single_action_space = space_from_spec(self._core.action_space())
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._discrete = isinstance(self.single_action_space, gym.spaces.Discrete)
        self._act_dim = 1 if self._discrete else int(self.single_action_space.shape[0])
        self.task = task

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        if seed is not None and not isinstance(seed, (int, np.integer)):
            raise _uav.ConfigError(
                "invalid value for `seed`: the vector environment takes one int (copy i gets seed + i)"
            )
        if seed is not None:
            self._np_random, self._np_random_seed = gym.utils.seeding.np_random(int(seed))
        states = None
        if options and options.get("state") is not None:
            arr = np.asarray(options["state"], dtype=np.float64)
            states = [list(map(float, row)) for row in arr.reshape(self.num_envs, -1)]
        return self._core.reset(None if seed is None else int(seed), states)

    def step(
        self, actions: Any
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any]]:
        a = np.asarray(actions, dtype=np.float32)
        if a.shape != (self.num_envs, self._act_dim):
            a = a.reshape(self.num_envs, self._act_dim)
        out = self._core.step(a)
        info = out[4]
        if "final_obs" in info:
            # Gymnasium's layout: one observation object per copy, None where no episode ended.
            rows = info["final_obs"]
            final = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(info["_final_obs"]):
                final[i] = rows[i]
            info["final_obs"] = final
        return out

    def states(self) -> np.ndarray:
        """Every copy's full simulator state, ``(num_envs, state_dim)`` float64."""
        return self._core.states()

    def close_extras(self, **kwargs: Any) -> None:
        pass
