"""Environment steps per second: uav's Rust environments from Python against Gymnasium's own.

    python python/bench/bench_envs.py [--seconds 2] [--num-envs 1024]

Rows: a single Pendulum step from Python, bare and through gymnasium.make's wrappers, and
N copies stepped at once (uav's vector env against gymnasium.vector.SyncVectorEnv of N
Gymnasium Pendulums). Each figure is the best of five windows. Prints the core count and CPU.
"""

from __future__ import annotations

import argparse
import os
import platform
import time

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.pendulum import PendulumEnv

import uav


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def best_rate(run_chunk, seconds: float, windows: int = 5) -> float:
    """Steps per second of the best of ``windows`` equal windows: on a shared machine the
    best window is the one least disturbed by other processes."""
    best = 0.0
    for _ in range(windows):
        steps, t0 = 0, time.perf_counter()
        while True:
            steps += run_chunk()
            elapsed = time.perf_counter() - t0
            if elapsed >= seconds / windows:
                break
        best = max(best, steps / elapsed)
    return best


def single_rate(env, seconds: float) -> float:
    env.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-2, 2, size=(4096, 1)).astype(np.float32)
    step = env.step

    def chunk() -> int:
        for a in actions:
            _, _, term, trunc, _ = step(a)
            if term or trunc:
                env.reset()
        return len(actions)

    return best_rate(chunk, seconds)


def vector_rate(venv, n: int, seconds: float) -> float:
    venv.reset(seed=0)
    actions = np.random.default_rng(0).uniform(-2, 2, size=(4, n, 1)).astype(np.float32)

    def chunk() -> int:
        for a in actions:
            venv.step(a)
        return len(actions) * n

    return best_rate(chunk, seconds)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=5.0, help="time per row and library (s), in 5 windows")
    p.add_argument("--num-envs", type=int, default=1024, help="copies in the vector rows")
    args = p.parse_args()
    n = args.num_envs
    print(f"cores: {os.cpu_count()}, cpu: {cpu_name()}, python {platform.python_version()}, "
          f"gymnasium {gym.__version__}, numpy {np.__version__}, uav {uav.__version__}")

    rows = []
    g = single_rate(PendulumEnv(), args.seconds)
    u = single_rate(uav.make("uav/Pendulum-v1"), args.seconds)
    rows.append(("single env.step, bare env", g, u))
    g = single_rate(gym.make("Pendulum-v1"), args.seconds)
    u = single_rate(gym.make("uav/Pendulum-v1"), args.seconds)
    rows.append(("single env.step, gymnasium.make wrappers", g, u))
    sync = gym.vector.SyncVectorEnv([PendulumEnv for _ in range(n)])
    g = vector_rate(sync, n, args.seconds)
    u = vector_rate(uav.make_vec("uav/Pendulum-v1", n), n, args.seconds)
    rows.append((f"{n} copies, SyncVectorEnv vs uav.make_vec", g, u))

    print(f"{'row':44} {'gymnasium steps/s':>18} {'uav steps/s':>14} {'speed-up':>9}")
    for name, g, u in rows:
        print(f"{name:44} {g:18,.0f} {u:14,.0f} {u / g:8.1f}x")


if __name__ == "__main__":
    main()
