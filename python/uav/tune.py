"""Sweeps on a Ray cluster: the grid of ``uav sweep`` handed to Ray Tune, one trial a run.

Each trial calls :func:`uav.train` in its Ray worker and writes exactly the run directory
``uav sweep`` (and so ``uav train``) writes, under ``storage``; ``storage`` must be a folder
every node can reach (NFS or similar) when the cluster has more than one node. While the run
trains, the trial reports each new row of the run's ``evaluations.csv`` to Tune
(``step``, ``mean_return``, ``std_return``), so Tune's schedulers and loggers see the
learning curve.

Ray is an optional dependency (``pip install "./python[ray]"``); nothing else in the
package imports it.

    import uav.tune
    rows = uav.tune.run("pendulum", "td3", seeds=range(10),
                        grid={"train.batch_size": [64, 128]},
                        storage="/shared/sweeps/pendulum", address="auto")
"""

from __future__ import annotations

import csv
import itertools
import threading
import time
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .training import _toml_value, train


def grid_points(grid: Mapping[str, Sequence[Any]]) -> list[list[tuple[str, Any]]]:
    """The cartesian product of the grid's values, in the order ``uav sweep`` walks it."""
    keys = list(grid)
    return [list(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def run_dir_name(point: Sequence[tuple[str, Any]], seed: int) -> str:
    """The folder ``uav sweep`` gives the run of ``point`` and ``seed``."""
    sets = [f"{k}={_toml_value(v)}" for k, v in point]
    if not sets:
        return f"default__seed{seed}"
    name = "__".join(sets)
    name = "".join(c if (c.isascii() and c.isalnum()) or c in "=._-" else "_" for c in name)
    return f"{name}__seed{seed}"


def _evaluations(path: Path) -> list[dict[str, float]]:
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except FileNotFoundError:
        return []
    return [
        {"step": int(r["step"]), "mean_return": float(r["mean_return"]), "std_return": float(r["std_return"])}
        for r in rows
    ]


def run(
    task: str,
    algo: str | None = None,
    *,
    seeds: Iterable[int] = range(5),
    grid: Mapping[str, Sequence[Any]] | None = None,
    storage: str | Path,
    steps: int | None = None,
    episodes: int | None = None,
    address: str | None = None,
    num_cpus: int | None = None,
    cpus_per_trial: float = 1.0,
    poll_s: float = 0.2,
) -> list[dict[str, Any]]:
    """Trains every (grid point, seed) pair as a Ray Tune trial; returns one row per run.

    ``address`` is an existing cluster's address (``"auto"``, ``"ray://head:10001"``); without
    it, and with Ray not yet started in this process, a local Ray instance is started with
    ``num_cpus`` CPUs. Each trial takes ``cpus_per_trial`` CPUs (one run is single-threaded).
    Rows hold ``point`` (``key=value`` strings), ``seed``, ``run_dir``, ``final_mean_return``
    and ``evaluations`` (every evaluation Tune received), in grid-then-seed order.
    """
    import ray
    from ray import tune

    storage = Path(storage).resolve()
    storage.mkdir(parents=True, exist_ok=True)
    points = grid_points(grid or {})
    seeds = [int(s) for s in seeds]
    if not ray.is_initialized():
        ray.init(address=address, num_cpus=None if address else num_cpus, include_dashboard=False, log_to_driver=False)

    def trainable(config: dict[str, Any]) -> None:
        point = points[config["point"]]
        seed = config["seed"]
        out = storage / run_dir_name(point, seed)
        outcome: dict[str, Any] = {}

        def work() -> None:
            try:
                outcome["run"] = train(
                    task, algo, seed=seed, config=dict(point), out=out, force=True, steps=steps, episodes=episodes
                )
            except BaseException as e:  # handed to the trial's thread below
                outcome["error"] = e

        worker = threading.Thread(target=work)
        worker.start()
        sent = 0
        while True:
            alive = worker.is_alive()
            rows = _evaluations(out / "evaluations.csv")
            for r in rows[sent:]:
                tune.report(r)
            sent = len(rows)
            if not alive:
                break
            time.sleep(poll_s)
        worker.join()
        if "error" in outcome:
            raise outcome["error"]

    space = {"point": tune.grid_search(list(range(len(points)))), "seed": tune.grid_search(seeds)}
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space=space,
        run_config=tune.RunConfig(name="uav", storage_path=str(storage / "_tune"), verbose=0),
    )
    results = tuner.fit()
    errors = [r.error for r in results if r.error is not None]
    if errors:
        raise errors[0]
    rows = []
    for p, point in enumerate(points):
        for seed in seeds:
            out = storage / run_dir_name(point, seed)
            evals = _evaluations(out / "evaluations.csv")
            rows.append(
                {
                    "point": [f"{k}={_toml_value(v)}" for k, v in point],
                    "seed": seed,
                    "run_dir": out,
                    "final_mean_return": evals[-1]["mean_return"] if evals else None,
                    "evaluations": evals,
                }
            )
    return rows
