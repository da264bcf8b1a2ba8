"""Spinal from Python: neural locomotion controllers as `.circuit` files, compiled to native step
functions.

    >>> import numpy, spinal
    >>> c = spinal.compile("circuits/bench/quad4.circuit")
    >>> trace = c.run(1000)                # a whole run in Rust; NumPy arrays out
    >>> trace["torque_lf"][:3]
    >>> spinal.sweep(spinal.compile("circuits/neurons/matsuoka.circuit", circuit="Matsuoka"),
    ...              params={"w_fe": numpy.linspace(-0.5, -5, 46)}, steps=40000,
    ...              metrics=["amplitude(torque) from 20000"])

* `compile(path_or_source, backend="jit")` -> `Circuit` (ports, parameters, `run`, `step`);
* `sweep(circuit, params, steps, metrics)`: every parameter set on every core;
* `simulate(circuit, robot, ...)`: a closed-loop run on a simulated robot, its report
  (`video="walk.mp4"` films it);
* `Renderer(robot)`: the robot's scene in a given pose, as an `(H, W, 3)` uint8 array;
* `trials(circuit, robot, trials=N, vary={...})`: a family of perturbed robots, `spinal trials`'s
  table as NumPy arrays and its summary;
* `tune(circuit, robot, params={...}, objective=...)`: `spinal tune`, CMA-ES over parameters (and
  the robot file's model values, `model_values(robot)`) with a campaign per candidate (`Tuner`
  is its ask/tell search);
* `SimSession`: the same run, handed back to Python every few ticks;
* `spinal.gym.RobotEnv`: a Gymnasium environment over a simulated robot; with Gymnasium
  installed, `import spinal` registers `gymnasium.make("spinal/KimuraQuadruped-v0")` and the
  other three robots' ids;
* `spinal.robots.path("quadruped")`: the robot files shipped in the package;
* `spinal.ray.sweep_sim`, `spinal.ray.trials`, `spinal.ray.tune`: closed-loop runs split into
  Ray tasks.

Errors in a circuit raise `CircuitError`, whose message is the rendered diagnostic. A path
spelled as `import` spells it (`spinal.compile("std/neurons/matsuoka")`) names the standard
library inside the package.
"""

from ._spinal import (
    Circuit,
    CircuitError,
    Renderer,
    SimSession,
    Tuner,
    __version__,
    compile,
    model_values,
)
from . import _spinal, robots
from ._progress import wrap as _with_progress

# `progress=`: a callable progress(done, total), True (a progress bar: tqdm's when installed) or
# None; called from the engine while it runs (sweeps: parameter sets, trials: runs, simulate:
# simulated seconds, tune: candidates).
sweep = _with_progress(_spinal.sweep, "sweep")
trials = _with_progress(_spinal.trials, "trials")
simulate = _with_progress(_spinal.simulate, "simulate")

from .tuning import tune  # noqa: E402  (after trials: tune runs campaigns through it)

try:  # Gymnasium is optional: with it, the robots' environment ids are registered.
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:  # pragma: no cover - depends on the environment
    pass
else:
    from . import gym as _gym  # noqa: F401  (registers on import)

__all__ = [
    "Circuit",
    "CircuitError",
    "Renderer",
    "SimSession",
    "Tuner",
    "__version__",
    "compile",
    "model_values",
    "robots",
    "simulate",
    "sweep",
    "trials",
    "tune",
]
