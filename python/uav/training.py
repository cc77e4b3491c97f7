"""Training with the project's own algorithms, writing the run directory ``uav train`` writes."""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import _uav

__all__ = ["Run", "train", "resume", "evaluate"]

@dataclass(frozen=True)
class Run:
    """A run directory and what its training reported."""

    run_dir: Path
    complete: bool
    steps: int
    final_mean_return: float | None
    wall_s: float

    @property
    def policy_path(self) -> Path:
        """The stem of the policy files (``policy.safetensors`` + ``policy.json``)."""
        return self.run_dir / "policy"

    def load_policy(self) -> "_uav.Policy":
        """The run's trained policy."""
        return _uav.Policy.load(str(self.run_dir))

    @property
    def metrics(self) -> dict[str, np.ndarray]:
        """``metrics.csv`` (one row per training episode) as columns."""
        return _read_csv(self.run_dir / "metrics.csv")

    @property
    def evaluations(self) -> dict[str, np.ndarray]:
        """``evaluations.csv`` (one row per periodic evaluation) as columns."""
        cols = _read_csv(self.run_dir / "evaluations.csv", keep_text={"returns"})
        return cols

    @property
    def status(self) -> dict[str, Any]:
        """``status.json``: ``running``, ``interrupted`` or ``complete`` and the step."""
        return json.loads((self.run_dir / "status.json").read_text())


def _read_csv(path: Path, keep_text: set[str] = frozenset()) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    out: dict[str, np.ndarray] = {}
    for j, name in enumerate(header):
        values = [r[j] if j < len(r) else "" for r in body]
        if name in keep_text:
            out[name] = np.array(values, dtype=object)
        else:
            out[name] = np.array([float(v) if v != "" else np.nan for v in values], dtype=np.float64)
    return out


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        return repr(float(v))
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise _uav.ConfigError(f"config value {v!r} is not a number, bool, string or list")


def _flatten(config: Mapping[str, Any], prefix: str = "") -> list[str]:
    sets = []
    for k, v in config.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            sets.extend(_flatten(v, key + "."))
        else:
            sets.append(f"{key}={_toml_value(v)}")
    return sets


def _guarded(call, *args, **kwargs) -> Run:
    # Ctrl-C during the call raises the run's own stop token (the run checkpoints and
    # returns incomplete); the KeyboardInterrupt is raised here, from the run's summary, so
    # the process can go on and train again.
    summary = call(*args, **kwargs)
    run = Run(
        run_dir=Path(summary["run_dir"]),
        complete=bool(summary["complete"]),
        steps=int(summary["steps"]),
        final_mean_return=summary.get("final_mean_return"),
        wall_s=float(summary["wall_s"]),
    )
    if not run.complete:
        err = KeyboardInterrupt(
            f"training stopped at step {run.steps} with a checkpoint in {run.run_dir} "
            f"(continue it with uav.resume({str(run.run_dir)!r}))"
        )
        err.run = run  # type: ignore[attr-defined]
        raise err
    return run


def train(
    task: str,
    algo: str | None = None,
    *,
    seed: int | None = None,
    config: Mapping[str, Any] | None = None,
    out: str | Path | None = None,
    force: bool = False,
    preset: str | None = None,
    steps: int | None = None,
    episodes: int | None = None,
    config_file: str | Path | None = None,
    progress: bool = False,
) -> Run:
    """Trains ``algo`` on ``task`` as ``uav train`` does and returns the run.

    ``config`` holds config keys, nested (``{"train": {"batch_size": 64}}``) or dotted
    (``{"train.batch_size": 64}``); they apply as ``--set`` does, after the preset,
    ``config_file``, ``algo``, ``seed``, ``steps`` and ``episodes``. ``out`` is the run
    directory (default ``runs/<task>__<algo>__<seed>__<time>``); an existing one is only
    overwritten with ``force``.

    The GIL is released while training. Ctrl-C stops the run at the next step with a
    checkpoint (``status.json`` says ``interrupted``) and raises ``KeyboardInterrupt``
    (its ``run`` attribute is the :class:`Run`); ``resume`` continues it, in this process
    or another, and further trainings in this process run as usual.
    """
    return _guarded(
        _uav.train_run,
        task,
        algo=algo,
        seed=seed,
        sets=_flatten(config or {}),
        out=None if out is None else str(out),
        force=force,
        preset=preset,
        steps=steps,
        episodes=episodes,
        config_file=None if config_file is None else str(config_file),
        progress=progress,
    )


def resume(run_dir: str | Path, progress: bool = False) -> Run:
    """Continues the run in ``run_dir`` from its newest checkpoint (as ``uav train --resume``)."""
    return _guarded(_uav.resume_run, str(run_dir), progress=progress)


def evaluate(
    run_dir: str | Path, episodes: int | None = None, seed: int | None = None, scenario: str | None = None
) -> dict[str, Any]:
    """The deterministic evaluation of a run's policy, as ``uav eval RUN --scenario SCENARIO
    --json``: ``scenario`` is one of the task's (``curve``, ``scenario-2``, ``loe``,
    ``loe@random`` for a fault-tolerant run on drawn references, ...) or ``None`` for its
    default. ``None`` for ``episodes`` and ``seed`` takes the command's defaults: the task's
    episodes (10; landing 100; fault-tolerant 1) from seed 0, and for drawn references 20
    episodes from seed 1,000,000, which no training draws from."""
    return _uav.eval_run(str(run_dir), episodes=episodes, seed=seed, scenario=scenario)
