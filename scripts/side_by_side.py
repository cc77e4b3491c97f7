#!/usr/bin/env python3
"""A task learned by `uav train` and by Stable-Baselines3 on the same settings, flown on the
same evaluation episodes beside the task's classical baselines.

For each seed: `uav train TASK --algo ALGO --seed S` writes its run; its resolved
`config.toml` gives SB3 the same networks, learning rates, discount, Polyak rate, batch,
buffer, learning starts, exploration noise and number of steps; SB3 trains on the same
task through the wheel (`uav.sb3.VecEnv`, one environment, the task's normalised actions).
Then both deterministic policies fly episodes seeded EVAL_SEED, EVAL_SEED + 1, ... (what
`uav eval RUN --seed EVAL_SEED` flies, the task's baselines beside the policy), and one
JSON line per seed and a summary (mean and spread across seeds) are printed.

    python scripts/side_by_side.py --task hover --algo td3 --seeds 0 1 2 --out /tmp/sbs

Needs the wheel (`pip install ./python`), stable-baselines3 and the `uav` command (`--uav`,
default `target/release/uav`). TD3 and SAC only.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

import uav
from uav.sb3 import VecEnv


def sb3_model(algo: str, cfg: dict, env: VecEnv, seed: int):
    import stable_baselines3 as sb3
    from stable_baselines3.common.noise import NormalActionNoise

    a, t = cfg[algo], cfg["train"]
    if a["actor_lr"] != a["critic_lr"]:
        print(f"note: SB3 takes one learning rate; using the actor's {a['actor_lr']}", file=sys.stderr)
    common = dict(
        learning_rate=a["actor_lr"],
        buffer_size=t["buffer_size"],
        learning_starts=t["learning_starts"],
        batch_size=t["batch_size"],
        tau=a["tau"],
        gamma=a["gamma"],
        train_freq=t["train_freq"],
        gradient_steps=t["gradient_steps"],
        policy_kwargs=dict(net_arch=dict(pi=a["actor_hidden"], qf=a["critic_hidden"])),
        seed=seed,
        verbose=0,
    )
    if algo == "td3":
        noise = t["noise"]
        if noise["kind"] != "gaussian":
            raise SystemExit(f"only Gaussian exploration maps onto SB3's TD3 (the run has {noise['kind']})")
        dim = env.action_space.shape[0]
        return sb3.TD3(
            "MlpPolicy",
            env,
            action_noise=NormalActionNoise(np.zeros(dim), noise["sigma"] * np.ones(dim)),
            policy_delay=a["policy_delay"],
            target_policy_noise=a["target_noise"],
            target_noise_clip=a["target_noise_clip"],
            **common,
        )
    if algo == "sac":
        ent = f"auto_{a['initial_alpha']}" if a["autotune_alpha"] else a["initial_alpha"]
        target = a.get("target_entropy")
        return sb3.SAC("MlpPolicy", env, ent_coef=ent, target_entropy="auto" if target is None else target, **common)
    raise SystemExit(f"--algo {algo}: td3 or sac")


def fly_sb3(model, task: str, episodes: int, seed: int) -> dict:
    env = uav.make(task, action_scale="normalized", seed=seed)
    returns, successes, metrics = [], [], {}
    # The per-step scalars; what the last step adds to them are the episode's figures.
    step_keys: set[str] | None = None
    for k in range(episodes):
        obs, _ = env.reset(seed=seed + k)
        total, done = 0.0, False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, r, term, trunc, info = env.step(action)
            total += float(r)
            done = term or trunc
            if step_keys is None and not done:
                step_keys = set(info)
        returns.append(total)
        if "success" in info:
            successes.append(float(info["success"]))
        for name, v in info.items():
            if name != "success" and isinstance(v, (int, float)) and name not in (step_keys or set()):
                metrics.setdefault(name, []).append(float(v))
    return {
        "mean_return": statistics.fmean(returns),
        "success_rate": statistics.fmean(successes) if successes else None,
        "metrics": {k: statistics.fmean(v) for k, v in metrics.items()},
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--task", required=True)
    p.add_argument("--algo", required=True, choices=["td3", "sac"])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2])
    p.add_argument("--steps", type=int, help="steps of both (default: the preset's)")
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--eval-seed", type=int, default=500)
    p.add_argument("--uav", default="target/release/uav")
    p.add_argument("--out", type=Path, required=True)
    args = p.parse_args()
    rows = []
    for seed in args.seeds:
        run = args.out / f"uav-{args.task}-{args.algo}-{seed}"
        cmd = [args.uav, "train", args.task, "--algo", args.algo, "--seed", str(seed), "--quiet", "--force",
               "--out", str(run)]
        if args.steps:
            cmd += ["--steps", str(args.steps)]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        uav_wall = time.perf_counter() - t0
        ev = json.loads(subprocess.run(
            [args.uav, "eval", str(run), "--episodes", str(args.episodes), "--seed", str(args.eval_seed), "--json"],
            check=True, capture_output=True, text=True).stdout)
        cfg = tomllib.loads((run / "config.toml").read_text())
        env = VecEnv(args.task, num_envs=1, seed=seed, action_scale="normalized")
        model = sb3_model(args.algo, cfg, env, seed)
        t0 = time.perf_counter()
        model.learn(total_timesteps=cfg["train"]["total_steps"])
        sb3_wall = time.perf_counter() - t0
        sb3 = fly_sb3(model, args.task, args.episodes, args.eval_seed)

        def fig(summary: dict) -> dict:
            return {"mean_return": summary["mean_return"], "success_rate": summary.get("success_rate"),
                    "metrics": {m["name"]: m["mean"] for m in summary["metrics"]}}

        row = {"seed": seed, "steps": cfg["train"]["total_steps"], "uav": fig(ev), "uav_wall_s": round(uav_wall, 1),
               "sb3": sb3, "sb3_wall_s": round(sb3_wall, 1),
               "baselines": {b["controller"]: fig(b) for b in ev["baselines"]}}
        rows.append(row)
        print(json.dumps(row), flush=True)
    summary = {}
    for who in ["uav", "sb3"] + list(rows[0]["baselines"]):
        figs = [r[who] if who in ("uav", "sb3") else r["baselines"][who] for r in rows]
        rates = [f["success_rate"] for f in figs if f["success_rate"] is not None]
        summary[who] = {
            "mean_return": [statistics.fmean(f["mean_return"] for f in figs),
                            statistics.pstdev(f["mean_return"] for f in figs)],
            "success_rate": [statistics.fmean(rates), statistics.pstdev(rates)] if rates else None,
        }
    print(json.dumps({"task": args.task, "algo": args.algo, "seeds": args.seeds, "summary": summary}))


if __name__ == "__main__":
    main()
