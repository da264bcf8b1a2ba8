"""Closed-loop parameter sweeps split into Ray tasks.

    >>> import ray, spinal.ray
    >>> ray.init()                      # or ray.init(address="auto") on a cluster
    >>> rows = spinal.ray.sweep_sim("circuits/robots/kimura_quadruped.circuit",
    ...                             "robots/quadruped/robot.toml",
    ...                             params={"k_tsr": [0.5, 0.7229, 1.0]}, duration=10.0)
    >>> [(r["params"]["k_tsr"], r["report"]["mean_speed_mps"]) for r in rows]
    >>> table = spinal.ray.trials("circuits/robots/kimura_quadruped.circuit",
    ...                           "robots/quadruped/robot.toml", trials=100,
    ...                           vary=[("mass", (0.85, 1.15))])
    >>> best, history = spinal.ray.tune("circuits/robots/kimura_quadruped.circuit",
    ...     "robots/quadruped/robot.toml", params={"k_tsr": (0.5, 1.5)},
    ...     objective="rate + median_distance_m / 100", trials=16, seed=1000)

Every parameter set of the Cartesian product of `params` (the first varying slowest) becomes one
Ray task that runs `spinal.simulate` (a whole `spinal sim` run) and returns its report. The
simulation is deterministic, so the rows are the same as `sweep_sim_local`'s, in the same
order, whatever the cluster. Paths are read by the workers: on a cluster of several machines,
start Ray with the project as its working directory (`ray.init(runtime_env={"working_dir":
"."})`, see docs/python.md), so that every worker sees the circuit and robot files.
"""

from __future__ import annotations

import itertools
from typing import Any, Mapping, Sequence

import ray

import spinal


def _points(params: Mapping[str, Sequence[float]]) -> list[dict[str, float]]:
    names = list(params)
    return [dict(zip(names, map(float, vals))) for vals in itertools.product(*params.values())]


def _run_one(circuit: str, robot: str, terrain: str | None, duration: float,
             point: dict[str, float], fixed: dict[str, float], backend: str) -> dict[str, Any]:
    """One closed-loop run: the body of a Ray task and of the in-process reference alike."""
    return spinal.simulate(circuit, robot, terrain=terrain, duration=duration,
                           set={**fixed, **point}, backend=backend)


_simulate = ray.remote(_run_one)


def sweep_sim(
    circuit: str,
    robot: str,
    params: Mapping[str, Sequence[float]],
    duration: float = 10.0,
    terrain: str | None = None,
    set: Mapping[str, float] | None = None,
    backend: str = "jit",
) -> list[dict[str, Any]]:
    """One Ray task per parameter set; returns `[{"params": {...}, "report": {...}}, ...]`."""
    points = _points(params)
    fixed = dict(set or {})
    futures = [
        _simulate.remote(circuit, robot, terrain, duration, p, fixed, backend) for p in points
    ]
    reports = ray.get(futures)
    return [{"params": p, "report": r} for p, r in zip(points, reports)]


def sweep_sim_local(
    circuit: str,
    robot: str,
    params: Mapping[str, Sequence[float]],
    duration: float = 10.0,
    terrain: str | None = None,
    set: Mapping[str, float] | None = None,
    backend: str = "jit",
) -> list[dict[str, Any]]:
    """`sweep_sim` in this process, one run after the other (the reference for Ray's rows)."""
    fixed = dict(set or {})
    return [
        {"params": p, "report": _run_one(circuit, robot, terrain, duration, p, fixed, backend)}
        for p in _points(params)
    ]


def _trials_part(circuit: str, robot: str, kwargs: dict[str, Any], indices: list[int]) -> dict[str, Any]:
    """One Ray task of `trials`: these trials of the campaign, on one thread."""
    table, _ = spinal.trials(circuit, robot, threads=1, indices=indices, **kwargs)
    return table


_trials_remote = ray.remote(_trials_part)


def _submit(circuit: str, robot: str, trials: int, tasks: int | None,
            kwargs: dict[str, Any]) -> list[Any]:
    """The Ray tasks of one campaign (their futures)."""
    kwargs = {**kwargs, "trials": trials}
    n_tasks = max(1, min(tasks or trials, trials))
    parts = [list(range(k, trials, n_tasks)) for k in range(n_tasks)]
    return [_trials_remote.remote(circuit, robot, kwargs, p) for p in parts]


def trials(
    circuit: str,
    robot: str,
    trials: int = 20,
    tasks: int | None = None,
    **kwargs: Any,
) -> dict[str, Any]:
    """`spinal.trials` spread over Ray tasks (`tasks` of them, default one per trial): returns
    the same table, row for row, as `spinal.trials(circuit, robot, trials, **kwargs)[0]` (every
    trial is a function of the campaign's seed and its index only)."""
    return _assemble(ray.get(_submit(circuit, robot, trials, tasks, kwargs)), trials)


def tune(
    circuit: str,
    robot: str,
    params: Mapping[str, tuple[float, float]],
    objective: str,
    generations: int = 8,
    population: int | None = None,
    tune_seed: int = 0,
    set: Mapping[str, float] | None = None,
    trials: int = 20,
    tasks: int | None = None,
    on_generation: Any = None,
    step: float = 0.3,
    **kwargs: Any,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """`spinal.tune` with every campaign of a generation spread over Ray tasks at once (`tasks`
    per candidate, default one per trial): the same search, the same candidates and scores, the
    same `(best, history)` as `spinal.tune(circuit, robot, params, objective, ...)`."""
    from .tuning import search, split_model_values

    if "compare" in kwargs:
        raise ValueError("`compare`: a candidate is scored on one arm")
    base_model = dict(kwargs.pop("model", None) or {})

    def run_generation(sets: list[dict[str, Any]]) -> list[dict[str, Any]]:
        futures = []
        for s in sets:
            params, values = split_model_values(robot, s)
            futures.append(_submit(circuit, robot, trials, tasks,
                                   {**kwargs, "set": list(params.items()),
                                    "model": {**base_model, **values}}))
        return [_assemble(ray.get(f), trials) for f in futures]

    return search(circuit, robot, params, objective, run_generation, generations, population,
                  tune_seed, set, on_generation, step)


def _assemble(tables: list[dict[str, Any]], trials: int) -> dict[str, Any]:
    """The tables of a campaign's tasks back into one, in campaign order."""
    import numpy as np

    # Back into campaign order: a row's trial index says where it goes.
    rows_by_trial: dict[int, list[tuple[dict[str, Any], int]]] = {}
    for t in tables:
        for i, trial in enumerate(t["trial"]):
            rows_by_trial.setdefault(int(trial), []).append((t, i))
    order = [rows_by_trial[k] for k in range(trials)]
    flat = [x for rows in order for x in rows]
    out: dict[str, Any] = {}
    for name in tables[0]:
        values = [t[name][i] for t, i in flat]
        first = tables[0][name]
        out[name] = np.array(values, dtype=first.dtype) if isinstance(first, np.ndarray) else values
    return out
