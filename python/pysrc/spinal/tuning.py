"""`spinal.tune`: `spinal tune` from Python, the search (`Tuner`, CMA-ES in Rust) asking for the
candidates of each generation and a campaign per candidate scoring them.

    >>> best, history = spinal.tune("circuits/robots/kimura_quadruped.circuit",
    ...     "robots/quadruped/robot.toml", params={"k_tsr": (0.5, 1.5)},
    ...     objective="rate + median_distance_m / 100", generations=8, trials=16,
    ...     vary=[("mass", (0.85, 1.15))], seed=1000)

The campaigns run on the training seeds (`seed`); check the best on seeds the search never saw
(`spinal.trials(..., seed=seed + 1, set=best["params"])`). `spinal.ray.tune` runs the same
search with every candidate's campaign split into Ray tasks, and ends where this one does.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Mapping, Sequence

from ._spinal import Tuner, model_values, param_values, trials as _trials


def start_values(circuit: str, robot: str, names: Sequence[str],
                 set: Mapping[str, float] | None = None) -> dict[str, float]:
    """Where the parameters are now: the circuit's defaults, the robot file's `[params]`, then
    `set`; a model value of the robot file (`spinal.model_values`) at its `default` or its value
    in `set` (the search starts there, as `spinal tune`'s does)."""
    values = param_values(circuit, robot, list(names), list((set or {}).items()))
    return dict(zip(names, values))


def split_model_values(robot: str, values: Mapping[str, float]) -> tuple[dict[str, float],
                                                                          dict[str, float]]:
    """`values` as (circuit parameters, the robot file's model values): `spinal.trials` takes
    the first as `set=` and the second as `model=`."""
    model = model_values(robot)
    params = {k: v for k, v in values.items() if k not in model}
    return params, {k: v for k, v in values.items() if k in model}


POOLED_COLUMNS = ["arm", "success", "distance_m", "mean_speed_mps"]


def pooled_search(
    tuner: Tuner,
    campaigns: Callable[[dict[str, float]], list[tuple[str, dict[str, Any]]]],
    generations: int,
    out: str,
    script: str,
) -> dict[str, Any]:
    """A search whose every candidate runs several campaigns (`campaigns(candidate)`: a list of
    (name, `spinal.trials` table), e.g. one per terrain, each with its own success condition)
    and is scored on their pooled table. Writes OUT/history.json (every candidate with each
    campaign's success rate) after every generation and OUT/best.toml (a `--set` file,
    headed by `script`); returns the best candidate."""
    os.makedirs(out, exist_ok=True)
    rates: list[dict[str, float]] = []
    for g in range(generations):
        tables = []
        for candidate in tuner.ask():
            pooled: dict[str, list[Any]] = {k: [] for k in POOLED_COLUMNS}
            per = {}
            for name, table in campaigns(candidate):
                for k in POOLED_COLUMNS:
                    pooled[k].extend(list(table[k]))
                per[name] = sum(bool(x) for x in table["success"]) / len(table["success"])
            rates.append(per)
            tables.append(pooled)
        tuner.tell(tables)
        history = [{**c, "rates": r} for c, r in zip(tuner.history, rates)]
        with open(os.path.join(out, "history.json"), "w") as f:
            json.dump(history, f, indent=1, default=str)
        best = tuner.best
        print(f"generation {g + 1}: best {best['score']:.3f} {best['params']}", flush=True)
    with open(os.path.join(out, "best.toml"), "w") as f:
        f.write(f"# {script}, score {best['score']}\n")
        for k, v in best["params"].items():
            f.write(f"{k} = {v!r}\n")
    return best


def search(
    circuit: str,
    robot: str,
    params: Mapping[str, tuple[float, float]],
    objective: str,
    run_generation: Callable[[list[dict[str, Any]]], list[dict[str, Any]]],
    generations: int = 8,
    population: int | None = None,
    tune_seed: int = 0,
    set: Mapping[str, float] | None = None,
    on_generation: Callable[[int, dict[str, Any]], None] | None = None,
    step: float = 0.3,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The loop: `run_generation(candidates)` turns the full `set` of every candidate into its
    campaign's table. Returns the best candidate and every candidate."""
    if generations < 1:
        raise ValueError("`generations` must be at least 1")
    fixed = dict(set or {})
    tuner = Tuner(list(params.items()), objective, population=population, seed=tune_seed,
                  start=start_values(circuit, robot, list(params), fixed), step=step)
    for g in range(generations):
        candidates = tuner.ask()
        tables = run_generation([{**fixed, **c} for c in candidates])
        tuner.tell(tables)
        if on_generation is not None:
            on_generation(g, tuner.best)
    return tuner.best, tuner.history


def tune(
    circuit: str,
    robot: str,
    params: Mapping[str, tuple[float, float]],
    objective: str,
    generations: int = 8,
    population: int | None = None,
    tune_seed: int = 0,
    set: Mapping[str, float] | None = None,
    on_generation: Callable[[int, dict[str, Any]], None] | None = None,
    step: float = 0.3,
    progress: Any = None,
    **trials_kwargs: Any,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """`spinal tune` in this process: every candidate's campaign is `spinal.trials(circuit,
    robot, set=..., **trials_kwargs)` on every core. Returns `(best, history)`: the best
    `{"params", "score", "summary", ...}` and every candidate told, in order. `progress`
    (a callable `progress(done, total)`, or True for a bar) hears of every candidate scored."""
    from ._progress import resolve

    if "compare" in trials_kwargs:
        raise ValueError("`compare`: a candidate is scored on one arm")

    base_model = dict(trials_kwargs.pop("model", None) or {})
    report, close = resolve(progress, "tune")
    done = [0]

    def run_generation(sets: list[dict[str, Any]]) -> list[dict[str, Any]]:
        tables = []
        for s in sets:
            params, values = split_model_values(robot, s)
            tables.append(_trials(circuit, robot, set=list(params.items()),
                                  model={**base_model, **values}, **trials_kwargs)[0])
            done[0] += 1
            if report is not None:
                report(done[0], generations * len(sets))
        return tables

    try:
        return search(circuit, robot, params, objective, run_generation, generations,
                      population, tune_seed, set, on_generation, step)
    finally:
        close()
