"""Stable-Baselines3's SAC on the fault-tolerant control tasks, beside ``uav train ftc``.

    python -m uav.sb3_ftc --seeds 0,1,2 --episodes 200 --out runs/sb3-ftc

trains SB3's SAC on ``uav/FtcLongitudinal-v0`` and ``uav/FtcLateral-v0`` with the settings
of ``uav train ftc --algo sac`` (section 5.3.1: three hidden layers of 32, learning rate
1e-3, gamma 0.98, tau 3e-3; the preset's batch 64, 1,000 random steps, a buffer of 200,000,
the temperature tuned toward ``-|A|`` from 1) on the same fault schedule (the first half of
the episodes healthy, then drawn faults), then flies each deterministic policy on the
evaluation references under each fault scenario and prints one JSON document: per seed,
axis and scenario the figures of ``uav reproduce fig-5.3`` (RMSE, largest error, largest
error in the 10 s after the fault, RMSE from ``late_after_s`` after the fault, recovery),
computed by the same environment, plus the training's wall time and per-episode returns.

The figures come from the environment's own end-of-episode metrics, so they are the ones
``uav eval`` reports for the project's agents.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time
from pathlib import Path
from typing import Any, Callable

import numpy as np

from . import _uav, make

__all__ = ["AXES", "agent_steps", "evaluate", "scenario_config", "train", "main"]

#: Axis name -> (task, tracked channels, the info name of each channel's error, unit scale).
AXES: dict[str, tuple[str, list[tuple[str, str, str]]]] = {
    "lon": ("ftc-lon", [("h", "error_h_m", "m")]),
    "lat": ("ftc-lat", [("psi", "error_psi_rad", "deg"), ("phi", "error_phi_rad", "deg")]),
}

#: Figure -> the name pattern of the environment's end-of-episode metric.
_METRICS = {
    "rmse": "rmse_{c}_{u}",
    "max_error": "max_error_{c}_{u}",
    "rmse_late": "rmse_late_{c}_{u}",
    "recovery_s": "recovery_time_{c}_s",
    "recovered": "recovered_{c}",
    "max_after_fault": "max_transient_{c}_{u}",
}


def _merge(base: dict[str, Any], extra: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in extra.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _merge(out[k], v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def scenario_config(config: dict[str, Any], scenario: str) -> dict[str, Any]:
    """``config`` set to fly the evaluation references under ``scenario``: ``none``,
    ``loe``, ``rudder-stuck`` or ``ACTUATOR:loe=E`` / ``ACTUATOR:stuck=DEG`` joined by '+'
    (as ``uav eval --fault``)."""
    faults: dict[str, Any]
    if scenario in ("none", "loe", "rudder-stuck"):
        faults = {"mode": scenario, "custom": []}
    else:
        custom = []
        for part in scenario.split("+"):
            actuator, _, rest = part.partition(":")
            kind, _, value = rest.partition("=")
            kinds = {"loe": "loss-of-effectiveness", "stuck": "stuck"}
            try:
                custom.append({"actuator": actuator, "kind": kinds[kind], "value": float(value)})
            except (KeyError, ValueError):
                raise _uav.ConfigError(
                    f"invalid fault scenario {scenario!r} (accepted: none, loe, rudder-stuck, "
                    "or ACTUATOR:loe=E / ACTUATOR:stuck=DEG joined by '+')"
                ) from None
        faults = {"mode": "custom", "custom": custom}
    return _merge(config, {"faults": faults, "reference": {"profile": "evaluation"}})


def evaluate(
    act: Callable[[np.ndarray], np.ndarray], axis: str, scenario: str, config: dict[str, Any]
) -> dict[str, dict[str, float]]:
    """Flies ``act`` (normalised observation -> action in [-1, 1]) for one evaluation
    episode of ``axis`` under ``scenario``; the figures per channel."""
    task, channels = AXES[axis]
    cfg = scenario_config(config, scenario)
    env = make(task, seed=0, action_scale="normalized", **cfg)
    obs, _ = env.reset(seed=0)
    while True:
        obs, _, terminated, truncated, info = env.step(np.asarray(act(obs), dtype=np.float32))
        if terminated or truncated:
            break
    figures = {}
    for name, _, unit in channels:
        f = {m: float(info[k.format(c=name, u=unit)]) for m, k in _METRICS.items()}
        f["recovered"] = bool(f["recovered"])
        f["unit"] = unit
        figures[name] = f
    return figures


def agent_steps(config: dict[str, Any]) -> int:
    """The agent's steps per episode: the model's steps over the action repeat, rounded up
    (the defaults are the tuned setting's: 1,000 and 4)."""
    n, k = int(config.get("episode_steps", 1000)), int(config.get("action_repeat", 4))
    return -(-n // k)


class _EpisodeReturns:
    """An SB3 callback keeping each finished episode's return."""

    def __new__(cls, *args: Any, **kwargs: Any):
        from stable_baselines3.common.callbacks import BaseCallback

        class Callback(BaseCallback):
            def __init__(self) -> None:
                super().__init__()
                self.returns: list[float] = []
                self._ret = 0.0

            def _on_step(self) -> bool:
                self._ret += float(self.locals["rewards"][0])
                if self.locals["dones"][0]:
                    self.returns.append(self._ret)
                    self._ret = 0.0
                return True

        return Callback()


def train(axis: str, seed: int, episodes: int, config: dict[str, Any], out: Path) -> dict[str, Any]:
    """Trains SB3's SAC on ``axis`` for ``episodes`` episodes; saves the model
    under ``out`` and returns its wall time, steps and per-episode returns."""
    import torch
    from stable_baselines3 import SAC

    # One thread: on two cores torch's pool costs more than it gains for 3 x 32 networks.
    torch.set_num_threads(1)
    task, _ = AXES[axis]
    env = make(task, seed=seed, action_scale="normalized", **config)
    steps = episodes * agent_steps(config)
    model = SAC(
        "MlpPolicy",
        env,
        learning_rate=1e-3,
        buffer_size=200_000,
        learning_starts=1_000,
        batch_size=64,
        tau=0.003,
        gamma=0.98,
        train_freq=1,
        gradient_steps=1,
        ent_coef="auto_1.0",
        target_entropy="auto",
        policy_kwargs={"net_arch": [32, 32, 32]},
        seed=seed,
        device="cpu",
        verbose=0,
    )
    callback = _EpisodeReturns()
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=callback)
    wall = time.perf_counter() - start
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / f"sb3_sac_{axis}_{seed}.zip")
    return {"model": model, "wall_s": wall, "steps": steps, "returns": callback.returns}


def _reuse(axis: str, seed: int, episodes: int, config: dict[str, Any], out: Path) -> dict[str, Any] | None:
    """The model a previous run saved for the same axis, seed, budget and settings (its
    figures are flown again, so new scenarios can be added without training again)."""
    from stable_baselines3 import SAC

    zip_path, json_path = out / f"sb3_sac_{axis}_{seed}.zip", out / f"sb3_sac_{axis}_{seed}.json"
    try:
        old = json.loads(json_path.read_text())
    except (OSError, ValueError):
        return None
    steps = episodes * agent_steps(config)
    if not zip_path.is_file() or old.get("steps") != steps or old.get("config", config) != config:
        return None
    model = SAC.load(zip_path, device="cpu")
    return {"model": model, "wall_s": old.get("wall_s", 0.0), "steps": steps, "returns": old.get("returns", [])}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m uav.sb3_ftc", description=__doc__.split("\n\n")[0])
    p.add_argument("--seeds", default="0,1,2", help="comma-separated seeds (default 0,1,2)")
    p.add_argument("--episodes", type=int, default=200, help="training episodes per agent (default 200)")
    p.add_argument(
        "--scenarios",
        default="none,loe,rudder-stuck",
        help="comma-separated fault scenarios to evaluate (default none,loe,rudder-stuck)",
    )
    p.add_argument("--config", default="{}", help="the [ftc] settings as JSON (default {})")
    p.add_argument("--axes", default="lon,lat", help="lon, lat or both (default lon,lat)")
    p.add_argument("--out", type=Path, required=True, help="where the models and the JSON go")
    a = p.parse_args(argv)
    try:
        seeds = [int(s) for s in a.seeds.split(",") if s]
        config = json.loads(a.config)
        if not isinstance(config, dict):
            raise ValueError("--config must be a JSON object")
        axes = [x for x in a.axes.split(",") if x]
        for x in axes:
            if x not in AXES:
                raise ValueError(f"invalid axis {x!r} (accepted: lon, lat)")
        if a.episodes < 1 or a.episodes > 100_000:
            raise ValueError(f"invalid --episodes {a.episodes} (accepted: 1 to 100000)")
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    config = _merge({"faults": {"healthy_episodes": a.episodes // 2}}, config)
    scenarios = [s for s in a.scenarios.split(",") if s]
    report: dict[str, Any] = {"episodes": a.episodes, "config": config, "runs": []}
    for seed in seeds:
        for axis in axes:
            t = _reuse(axis, seed, a.episodes, config, a.out)
            if t is None:
                t = train(axis, seed, a.episodes, config, a.out)
            model = t.pop("model")

            def act(obs: np.ndarray, model=model) -> np.ndarray:
                return model.predict(obs, deterministic=True)[0]

            figures = {s: evaluate(act, axis, s, config) for s in scenarios}
            run = {"seed": seed, "axis": axis, **t, "config": config, "figures": figures}
            report["runs"].append(run)
            # Each agent's figures as soon as it is flown: a long comparison cut short keeps
            # what it finished.
            a.out.mkdir(parents=True, exist_ok=True)
            (a.out / f"sb3_sac_{axis}_{seed}.json").write_text(json.dumps(run, indent=1))
            print(
                f"sb3 sac {axis} seed {seed}: {t['steps']} steps in {t['wall_s']:.1f} s",
                file=sys.stderr,
                flush=True,
            )
    a.out.mkdir(parents=True, exist_ok=True)
    (a.out / "sb3_ftc.json").write_text(json.dumps(report, indent=1))
    print(json.dumps(report))
    return 0


if __name__ == "__main__":
    sys.exit(main())
