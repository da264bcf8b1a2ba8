"""Type stubs of the Rust core (`python/src`)."""

from typing import Any, Callable, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class CircuitError(ValueError):
    """A circuit that does not compile; the message is the rendered diagnostic."""

Port = dict[str, Any]  # name, kind ("num" | "bool"), default, unit, range, limit

class Circuit:
    """A compiled circuit: one running instance on the JIT or the interpreter."""

    @property
    def name(self) -> str: ...
    @property
    def backend(self) -> str: ...
    @property
    def inputs(self) -> list[Port]: ...
    @property
    def outputs(self) -> list[Port]: ...
    @property
    def params(self) -> dict[str, float]: ...
    @property
    def dt(self) -> float: ...
    def set_param(self, name: str, value: float) -> None: ...
    def reset(self) -> None: ...
    def state(self) -> dict[str, float]: ...
    def step(self, inputs: dict[str, float | Sequence[float]] | None = None) -> npt.NDArray[np.float64]: ...
    def run(
        self,
        steps: int,
        inputs: dict[str, float | Sequence[float] | npt.NDArray[np.float64]] | None = None,
        set: dict[str, float] | None = None,
    ) -> dict[str, npt.NDArray[np.float64]]: ...

def compile(
    path_or_source: str,
    backend: str = "jit",
    circuit: str | None = None,
    probes: Sequence[str] | None = None,
) -> Circuit: ...
def sweep(
    circuit: Circuit,
    params: dict[str, Sequence[float] | npt.NDArray[np.float64]],
    steps: int,
    metrics: Sequence[str],
    threads: int | None = None,
    lanes: int = 16,
    progress: Callable[[float, float | None], None] | None = None,
) -> dict[str, Any]: ...
def simulate(
    circuit: str,
    robot: str,
    terrain: str | None = None,
    duration: float = 10.0,
    set: dict[str, float] | None = None,
    backend: str = "jit",
    model: dict[str, float | str] | None = None,
    video: str | None = None,
    camera: str = "track",
    video_size: tuple[int, int] = (480, 360),
    fps: float | None = None,
    progress: Callable[[float, float | None], None] | None = None,
) -> dict[str, Any]: ...

class Renderer:
    """A robot file's scene drawn headless in a given pose (`qpos`)."""

    def __init__(
        self,
        robot: str,
        terrain: str | None = None,
        width: int = 480,
        height: int = 360,
        camera: str = "track",
        seed: int = 0,
    ) -> None: ...
    def start_pose(self) -> numpy.ndarray: ...
    def frame(self, qpos: numpy.ndarray, t: float = 0.0) -> numpy.ndarray: ...

def trials(
    circuit: str,
    robot: str,
    trials: int = 20,
    seed: int = 0,
    duration: float = 10.0,
    terrain: str | None = None,
    set: Sequence[tuple[str, float]] | None = None,
    model: dict[str, float | str] | None = None,
    vary: Sequence[tuple[str, tuple[float, float]]] | None = None,
    success: str = "!fell",
    compare: Sequence[tuple[str, float]] | None = None,
    threads: int | None = None,
    backend: str = "jit",
    indices: Sequence[int] | None = None,
    grid: Sequence[tuple[str, Sequence[float]]] | None = None,
    fixed: Sequence[tuple[str, float]] | None = None,
    sensor_faults: Sequence[str] | None = None,
    columns: Sequence[str] | None = None,
    progress: Callable[[float, float | None], None] | None = None,
) -> tuple[dict[str, Any], dict[str, Any]]: ...

def param_values(
    circuit: str,
    robot: str,
    names: Sequence[str],
    set: Sequence[tuple[str, float]] | None = None,
) -> list[float]: ...

def model_values(robot: str) -> dict[str, dict[str, Any]]: ...

class Tuner:
    """`spinal tune`'s search (CMA-ES over parameter ranges) and objective, ask/tell."""

    def __init__(
        self,
        params: Sequence[tuple[str, tuple[float, float]]],
        objective: str,
        population: int | None = None,
        seed: int = 0,
        start: dict[str, float] | None = None,
        step: float = 0.3,
    ) -> None: ...
    def ask(self) -> list[dict[str, float]]: ...
    def tell(self, tables: Sequence[dict[str, Any]]) -> list[float]: ...
    @property
    def generation(self) -> int: ...
    @property
    def best(self) -> dict[str, Any] | None: ...
    @property
    def history(self) -> list[dict[str, Any]]: ...

class SimSession:
    def __init__(
        self,
        circuit: str,
        robot: str,
        terrain: str | None = None,
        duration: float = 10.0,
        set: dict[str, float] | None = None,
        backend: str = "jit",
        ticks_per_step: int = 10,
        model: dict[str, float | str] | None = None,
    ) -> None: ...
    def observe(self) -> dict[str, Any] | None: ...
    def advance(
        self,
        params: dict[str, float] | None = None,
        offsets: dict[str, float] | None = None,
    ) -> dict[str, Any] | None: ...
    def close(self) -> None: ...
    def report(self) -> dict[str, Any] | None: ...
    @property
    def input_names(self) -> list[str]: ...
    @property
    def output_names(self) -> list[str]: ...
    @property
    def param_names(self) -> list[str]: ...
    @property
    def feet(self) -> list[str]: ...
    @property
    def tick_s(self) -> float: ...
