"""A Stable-Baselines3 ``VecEnv`` over the Rust vector environment (needs stable-baselines3).

    from uav.sb3 import VecEnv
    env = VecEnv("uav/Pendulum-v1", num_envs=8, seed=0)
    model = stable_baselines3.SAC("MlpPolicy", env)

It behaves as SB3's ``DummyVecEnv`` over the same environments: episodes restart in the
step that ends them, with ``infos[i]["terminal_observation"]`` and
``infos[i]["TimeLimit.truncated"]`` set as SB3 expects.
"""

from __future__ import annotations

from typing import Any, Iterable, Sequence

import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv as _Sb3VecEnv

from .vector import VectorEnv

__all__ = ["VecEnv"]


class VecEnv(_Sb3VecEnv):
    """``num_envs`` copies of task ``id`` stepped in Rust, for Stable-Baselines3."""

    def __init__(self, id: str, num_envs: int, seed: int | None = None, **config: Any) -> None:
        from . import _resolve

        self.venv = VectorEnv(
            _resolve(id).name, num_envs, seed=seed, autoreset_mode=AutoresetMode.SAME_STEP, **config
        )
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        seeds = [s for s in self._seeds if s is not None]
        seed = seeds[0] if seeds else None
        options = self._options[0] if self._options and self._options[0] else None
        obs, _ = self.venv.reset(seed=seed, options=options)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        obs, rewards, terminated, truncated, info = self.venv.step(self._actions)
        dones = terminated | truncated
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(dones):
            infos[i]["terminal_observation"] = info["final_obs"][i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
            final = info["final_info"]
            for k, v in final.items():
                if not k.startswith("_") and final[f"_{k}"][i]:
                    infos[i][k] = v[i].item()
        for k, v in info.items():
            if k.startswith("_") or k in ("final_obs", "final_info"):
                continue
            for i in np.flatnonzero(info[f"_{k}"]):
                infos[i][k] = v[i].item()
        return obs, rewards.astype(np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: None | int | Iterable[int]) -> Sequence[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, int):
            return [indices]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self.venv, attr_name) for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self.venv, attr_name, value)

    def env_method(self, method_name: str, *args, indices=None, **kwargs) -> list[Any]:
        raise NotImplementedError("the copies live in Rust; they have no per-copy Python methods")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]
