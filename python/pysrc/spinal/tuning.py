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

from typing import Any, Callable, Mapping, Sequence

from ._spinal import Tuner, param_values, trials as _trials


def start_values(circuit: str, robot: str, names: Sequence[str],
                 set: Mapping[str, float] | None = None) -> dict[str, float]:
    """Where the parameters are now: the circuit's defaults, the robot file's `[params]`, then
    `set` (the search starts there, as `spinal tune`'s does)."""
    values = param_values(circuit, robot, list(names), list((set or {}).items()))
    return dict(zip(names, values))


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
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The loop: `run_generation(candidates)` turns the full `set` of every candidate into its
    campaign's table. Returns the best candidate and every candidate."""
    if generations < 1:
        raise ValueError("`generations` must be at least 1")
    fixed = dict(set or {})
    tuner = Tuner(list(params.items()), objective, population=population, seed=tune_seed,
                  start=start_values(circuit, robot, list(params), fixed))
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
    **trials_kwargs: Any,
) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """`spinal tune` in this process: every candidate's campaign is `spinal.trials(circuit,
    robot, set=..., **trials_kwargs)` on every core. Returns `(best, history)`: the best
    `{"params", "score", "summary", ...}` and every candidate told, in order."""
    if "compare" in trials_kwargs:
        raise ValueError("`compare`: a candidate is scored on one arm")

    def run_generation(sets: list[dict[str, Any]]) -> list[dict[str, Any]]:
        return [_trials(circuit, robot, set=list(s.items()), **trials_kwargs)[0] for s in sets]

    return search(circuit, robot, params, objective, run_generation, generations, population,
                  tune_seed, set, on_generation)
