"""A Gymnasium environment over Spinal's simulated robots.

    >>> from spinal.gym import RobotEnv
    >>> env = RobotEnv("circuits/robots/kimura_quadruped.circuit", "robots/quadruped/robot.toml",
    ...                params={"k_tsr": (0.0, 2.0)})
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

The observation is the circuit's inputs as the robot's sensors give them (one float64 per input
port, in the circuit's order). An action sets chosen parameters (`params`: name -> (low, high);
the parameter takes the action's value, derived parameters follow) and adds offsets to chosen
inputs (`inputs`: name -> (low, high)). The reward is the torso's forward speed (m/s along +x,
averaged over the step) unless `reward` is a callable `reward(previous, current)` of two
observation dicts (`t`, `position`, `rpy`, `contact`, `feet`, `inputs`, `outputs`). An episode ends
(`terminated`) when the torso falls below the robot file's fall height or touches the ground,
or when the runner faults (its report is then in `info["report"]`), and is truncated after
`episode_s` seconds. Each step runs `ticks_per_step` controller ticks.

`render_mode="rgb_array"` makes `render()` return the robot as it is now, an `(H, W, 3)` uint8
array (`width`, `height`, `camera` as `spinal sim --video`), as Gymnasium's MuJoCo environments
do; it is drawn headless from a copy of the scene, so rendering changes no result.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping

import gymnasium
import numpy as np
from gymnasium import spaces

import spinal


def forward_speed(previous: Mapping[str, Any], current: Mapping[str, Any]) -> float:
    """Torso displacement along +x per second between two observations."""
    dt = current["t"] - previous["t"]
    return (current["position"][0] - previous["position"][0]) / dt if dt > 0 else 0.0


class RobotEnv(gymnasium.Env):
    """A circuit driving a simulated robot (MuJoCo), as a Gymnasium environment."""

    metadata = {"render_modes": ["rgb_array"]}

    def __init__(
        self,
        circuit: str,
        robot: str,
        terrain: str | None = None,
        *,
        params: Mapping[str, tuple[float, float]] | None = None,
        inputs: Mapping[str, tuple[float, float]] | None = None,
        reward: str | Callable[[Mapping[str, Any], Mapping[str, Any]], float] = "forward_speed",
        ticks_per_step: int = 10,
        episode_s: float = 10.0,
        set: Mapping[str, float] | None = None,
        backend: str = "jit",
        fall_height: float | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 360,
        camera: str = "track",
    ) -> None:
        super().__init__()
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r}: None or 'rgb_array'")
        self.render_mode = render_mode
        self._render_args = (int(width), int(height), str(camera))
        self._renderer: spinal.Renderer | None = None
        self._circuit = circuit
        self._robot = robot
        self._terrain = terrain
        self._set = dict(set or {})
        self._backend = backend
        self._ticks = int(ticks_per_step)
        self._episode_s = float(episode_s)
        self._params = dict(params or {})
        self._inputs = dict(inputs or {})
        if not self._params and not self._inputs:
            raise ValueError("choose at least one parameter (params=) or input (inputs=) to act on")
        if reward == "forward_speed":
            self._reward = forward_speed
        elif callable(reward):
            self._reward = reward
        else:
            raise ValueError(f"reward {reward!r}: 'forward_speed' or a callable")
        compiled = spinal.compile(circuit, backend=backend)
        self._input_names = [p["name"] for p in compiled.inputs]
        params_known = compiled.params
        for name in self._params:
            if name not in params_known:
                raise KeyError(f"no parameter `{name}` in {compiled.name}")
            if name == "dt":
                raise ValueError("`dt` cannot be an action")
        for name in self._inputs:
            if name not in self._input_names:
                raise KeyError(f"no input `{name}` in {compiled.name}")
        bounds = list(self._params.values()) + list(self._inputs.values())
        low = np.array([b[0] for b in bounds], dtype=np.float64)
        high = np.array([b[1] for b in bounds], dtype=np.float64)
        if not np.all(low < high):
            raise ValueError("every action bound must be (low, high) with low < high")
        self.action_space = spaces.Box(low, high, dtype=np.float64)
        self.observation_space = spaces.Box(
            -np.inf, np.inf, shape=(len(self._input_names),), dtype=np.float64
        )
        robot_file = _robot_file(robot)
        self._fall_height = fall_height if fall_height is not None else float(robot_file["fall_height"])
        self._tick_s = 1.0 / float(robot_file["control_hz"])
        # One frame per step: the environment's rate in simulated time.
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / (self._ticks * self._tick_s)}
        self._session: spinal.SimSession | None = None
        self._last: dict[str, Any] | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts a new run; the simulation is deterministic, so `seed` changes nothing in it."""
        super().reset(seed=seed)
        self.close()
        self._session = spinal.SimSession(
            self._circuit,
            self._robot,
            terrain=self._terrain,
            # Longer than the episode, so that truncation comes from `episode_s`.
            duration=self._episode_s + 2.0 * self._ticks * self._tick_s + 1.0,
            set=self._set,
            backend=self._backend,
            ticks_per_step=self._ticks,
        )
        self._last = self._session.observe()
        return self._obs(self._last), self._info(self._last)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._session is None or self._last is None:
            raise RuntimeError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        names = list(self._params)
        pins = {n: float(a[k]) for k, n in enumerate(names)}
        offsets = {n: float(a[len(names) + k]) for k, n in enumerate(self._inputs)}
        current = self._session.advance(pins, offsets)
        if current is None:
            # The run ended before this step: a fault (a non-finite value, an implausible or
            # stale sensor, a simulator instability) ends the episode; otherwise the run's
            # duration was reached. The last observation stands.
            report = self._session.report() or {}
            info = self._info(self._last)
            info["report"] = report
            failed = report.get("fault") is not None or bool(report.get("fell"))
            return self._obs(self._last), 0.0, failed, not failed, info
        reward = float(self._reward(self._last, current))
        self._last = current
        fell = bool(current["torso_contact"]) or current["position"][2] < self._fall_height
        truncated = current["t"] >= self._episode_s - 1e-9
        return self._obs(current), reward, fell, truncated and not fell, self._info(current)

    def render(self) -> np.ndarray | None:
        """The robot now, as an `(height, width, 3)` uint8 array (`render_mode="rgb_array"`)."""
        if self.render_mode is None:
            return None
        if self._renderer is None:
            w, h, camera = self._render_args
            self._renderer = spinal.Renderer(
                self._robot, self._terrain, width=w, height=h, camera=camera
            )
        if self._last is None:
            pose = self._renderer.start_pose()
            return self._renderer.frame(pose, 0.0)
        return self._renderer.frame(np.asarray(self._last["qpos"]), float(self._last["t"]))

    def close(self) -> None:
        if self._session is not None:
            self._session.close()
            self._session = None

    @staticmethod
    def _obs(o: Mapping[str, Any]) -> np.ndarray:
        return np.asarray(o["inputs"], dtype=np.float64).copy()

    @staticmethod
    def _info(o: Mapping[str, Any]) -> dict[str, Any]:
        return {
            "t": o["t"],
            "position": list(o["position"]),
            "rpy": list(o["rpy"]),
            "contact": list(o["contact"]),
            "feet": [list(f) for f in o["feet"]],
            "outputs": np.asarray(o["outputs"]).copy(),
        }


def _robot_file(robot: str) -> dict[str, Any]:
    import tomllib

    with open(robot, "rb") as f:
        return tomllib.load(f)
