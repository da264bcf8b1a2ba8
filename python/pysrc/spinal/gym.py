"""Gymnasium environments over Spinal's simulated robots (MuJoCo), shaped like Gymnasium's own
MuJoCo environments.

    >>> import gymnasium, spinal
    >>> env = gymnasium.make("spinal/KimuraQuadruped-v0")          # the four robots are registered
    >>> obs, info = env.reset(seed=0)
    >>> obs, reward, terminated, truncated, info = env.step(env.action_space.sample())

or with any circuit and robot file:

    >>> from spinal.gym import RobotEnv
    >>> env = RobotEnv("std/robots/kimura_quadruped", spinal.robots.path("quadruped"),
    ...                params={"k_tsr": (0.0, 2.0)})

**Actions** are float32 in [-1, 1] (`normalize_actions=False`: in physical units), mapped
linearly onto physical bounds that `info["action_low"]`, `info["action_high"]` and
`info["action"]` (the physical value applied) give:

* `action="params"` (the default for `RobotEnv`): chosen circuit parameters (`params`: name ->
  (low, high); the parameter takes the action's value, derived parameters follow) and offsets
  added to chosen inputs (`inputs`: name -> (low, high); the sum clamped to the port's range).
* `action="joints"` (the default of the registered ids): joint-level commands on the circuit's
  outputs (`joints`: output names; default every numeric output with a `limit`). With
  `joint_mode="residual"` the action is added to what the circuit commands, within
  ±`joint_scale` of each output's half span; with `"direct"` it replaces it, over the output's
  whole limit. Either way the command passes the runner's guards (limit, slew, NaN check)
  before it reaches the simulated motor, as any command does.

**Observations** (float64, finite bounds): `observation="sensors"` is the circuit's inputs as
the sensors give them, one per input port, bounded by each port's declared `range`;
`observation="full"` is the body's state as Gymnasium's MuJoCo environments give it: `qpos`,
`qvel`, the torso's velocity (m/s, world frame, averaged over the last tick) and each foot's
contact (0 or 1). `info` always carries the torso's `position`, `rpy`, `velocity`, the feet,
their contacts, `qpos`, `qvel` and `outputs`: the commands handed to the runner (the circuit's,
with joint actions added or in their place), before its guards clamp them to the limits.

**Reward** per step: `reward="forward_speed"` (the default) is the torso's displacement along
+x over the step divided by the step's duration (m/s); `"distance"` is that displacement
itself (m per step); or a callable `reward(previous, current)` of two observation dicts.

**Episodes** end (`terminated`) when the torso falls below the robot file's fall height or
touches the ground, or when the runner faults (its report in `info["report"]`), and are
truncated after `episode_s` seconds. Each step runs `ticks_per_step` controller ticks.

**Randomness**: `reset(seed=...)` seeds the environment's generator; every reset draws a new
robot from `perturb` (`{"mass": (0.9, 1.1), "friction": (0.7, 1.3), ...}`: any `--model` key
or model value of the robot file, drawn uniformly) and a new seed for the sensors' noise (the
robot file's sensor models; `model={"sensor_noise": 0}` makes them ideal). The same seed gives
the same episode, bit for bit.

`render_mode="rgb_array"` makes `render()` return the robot as it is now, an `(H, W, 3)` uint8
array (`width`, `height`, `camera` as `spinal sim --video`), drawn headless from a copy of the
scene, so rendering changes no result.
"""

from __future__ import annotations

from typing import Any, Callable, Mapping, Sequence

import gymnasium
import numpy as np
from gymnasium import spaces

import spinal

_BIG = float(np.finfo(np.float64).max)


def forward_speed(previous: Mapping[str, Any], current: Mapping[str, Any]) -> float:
    """Torso displacement along +x per second between two observations."""
    dt = current["t"] - previous["t"]
    return (current["position"][0] - previous["position"][0]) / dt if dt > 0 else 0.0


def distance(previous: Mapping[str, Any], current: Mapping[str, Any]) -> float:
    """Torso displacement along +x between two observations (m)."""
    return current["position"][0] - previous["position"][0]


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
        action: str = "params",
        joints: Sequence[str] | None = None,
        joint_mode: str = "residual",
        joint_scale: float = 0.25,
        normalize_actions: bool = True,
        observation: str = "sensors",
        reward: str | Callable[[Mapping[str, Any], Mapping[str, Any]], float] = "forward_speed",
        perturb: Mapping[str, tuple[float, float]] | None = None,
        model: Mapping[str, float] | None = None,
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
        if action not in ("params", "joints"):
            raise ValueError(f"action {action!r}: 'params' or 'joints'")
        if observation not in ("sensors", "full"):
            raise ValueError(f"observation {observation!r}: 'sensors' or 'full'")
        if joint_mode not in ("residual", "direct"):
            raise ValueError(f"joint_mode {joint_mode!r}: 'residual' or 'direct'")
        if not (joint_scale > 0):
            raise ValueError("joint_scale must be above 0")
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
        self._action_kind = action
        self._observation = observation
        self._normalize = bool(normalize_actions)
        self._perturb = {k: (float(lo), float(hi)) for k, (lo, hi) in (perturb or {}).items()}
        for k, (lo, hi) in self._perturb.items():
            if not lo <= hi:
                raise ValueError(f"perturb[{k!r}] = ({lo}, {hi}): expected low <= high")
        self._model = dict(model or {})
        if reward == "forward_speed":
            self._reward = forward_speed
        elif reward == "distance":
            self._reward = distance
        elif callable(reward):
            self._reward = reward
        else:
            raise ValueError(f"reward {reward!r}: 'forward_speed', 'distance' or a callable")
        compiled = spinal.compile(circuit, backend=backend)
        self._input_ports = compiled.inputs
        self._input_names = [p["name"] for p in compiled.inputs]
        self._output_index = {p["name"]: k for k, p in enumerate(compiled.outputs)}
        low, high = self._action_bounds(compiled, params, inputs, joints, joint_mode, joint_scale)
        self._phys_low, self._phys_high = low, high
        if self._normalize:
            ones = np.ones(len(low), dtype=np.float32)
            self.action_space = spaces.Box(-ones, ones, dtype=np.float32)
        else:
            self.action_space = spaces.Box(low.astype(np.float32), high.astype(np.float32), dtype=np.float32)
        robot_file = _robot_file(robot)
        self._feet = list(robot_file.get("feet", []))
        self._fall_height = fall_height if fall_height is not None else float(robot_file["fall_height"])
        self._tick_s = 1.0 / float(robot_file["control_hz"])
        self.observation_space = self._observation_space()
        # One frame per step: the environment's rate in simulated time.
        self.metadata = {**type(self).metadata, "render_fps": 1.0 / (self._ticks * self._tick_s)}
        self._session: spinal.SimSession | None = None
        self._last: dict[str, Any] | None = None
        self._last_action = np.zeros(len(low))

    # ------------------------------------------------------------------ spaces

    def _action_bounds(self, compiled, params, inputs, joints, joint_mode, joint_scale):
        self._params = dict(params or {})
        self._inputs = dict(inputs or {})
        self._joints: list[str] = []
        self._joint_mode = joint_mode
        if self._action_kind == "params":
            if joints is not None:
                raise ValueError("`joints` is for action='joints'")
            if not self._params and not self._inputs:
                raise ValueError("choose at least one parameter (params=) or input (inputs=) to act on")
            for name in self._params:
                if name not in compiled.params:
                    raise KeyError(f"no parameter `{name}` in {compiled.name}")
                if name == "dt":
                    raise ValueError("`dt` cannot be an action")
            for name in self._inputs:
                if name not in self._input_names:
                    raise KeyError(f"no input `{name}` in {compiled.name}")
            bounds = list(self._params.values()) + list(self._inputs.values())
        else:
            if self._params or self._inputs:
                raise ValueError("`params` and `inputs` are for action='params'")
            outputs = {p["name"]: p for p in compiled.outputs}
            commands = [
                p["name"] for p in compiled.outputs if p.get("limit") is not None and p.get("kind", "num") == "num"
            ]
            self._joints = list(joints) if joints is not None else commands
            if not self._joints:
                raise ValueError(f"{compiled.name} has no output with a `limit` to command")
            bounds = []
            for name in self._joints:
                if name not in outputs:
                    raise KeyError(f"no output `{name}` in {compiled.name}")
                limit = outputs[name].get("limit")
                if limit is None:
                    raise ValueError(f"output `{name}` states no `limit`: joint actions need one")
                lo, hi = float(limit[0]), float(limit[1])
                if joint_mode == "direct":
                    bounds.append((lo, hi))
                else:
                    half = joint_scale * (hi - lo) / 2.0
                    bounds.append((-half, half))
        low = np.array([b[0] for b in bounds], dtype=np.float64)
        high = np.array([b[1] for b in bounds], dtype=np.float64)
        if not np.all(low < high):
            raise ValueError("every action bound must be (low, high) with low < high")
        return low, high

    def _observation_space(self) -> spaces.Box:
        if self._observation == "sensors":
            lows, highs = [], []
            for p in self._input_ports:
                r = p.get("range")
                if p.get("kind") == "bool":
                    lows.append(0.0)
                    highs.append(1.0)
                elif r is not None:
                    lows.append(float(r[0]))
                    highs.append(float(r[1]))
                else:
                    lows.append(-_BIG)
                    highs.append(_BIG)
            return spaces.Box(np.array(lows), np.array(highs), dtype=np.float64)
        probe = spinal.SimSession(
            self._circuit, self._robot, terrain=self._terrain, duration=1.0, set=self._set,
            backend=self._backend, ticks_per_step=1, model={"sensor_noise": 0},
        )
        first = probe.observe()
        probe.close()
        n_body = len(first["qpos"]) + len(first["qvel"]) + 3
        n_feet = len(first["contact"])
        low = np.concatenate([np.full(n_body, -_BIG), np.zeros(n_feet)])
        high = np.concatenate([np.full(n_body, _BIG), np.ones(n_feet)])
        return spaces.Box(low, high, dtype=np.float64)

    def physical_action(self, action: np.ndarray) -> np.ndarray:
        """The physical values an action stands for (clipped to the action space first)."""
        a = np.clip(np.asarray(action, dtype=np.float64), self.action_space.low, self.action_space.high)
        if self._normalize:
            return self._phys_low + (a + 1.0) * 0.5 * (self._phys_high - self._phys_low)
        return a

    # ------------------------------------------------------------------ episodes

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Starts a new episode on a robot drawn from `perturb`, with new sensor noise."""
        super().reset(seed=seed)
        self.close()
        model = {k: float(self.np_random.uniform(lo, hi)) for k, (lo, hi) in sorted(self._perturb.items())}
        model["seed"] = int(self.np_random.integers(0, 2**31 - 1))
        model.update(self._model)
        self._drawn = model
        self._session = spinal.SimSession(
            self._circuit,
            self._robot,
            terrain=self._terrain,
            # Longer than the episode, so that truncation comes from `episode_s`.
            duration=self._episode_s + 2.0 * self._ticks * self._tick_s + 1.0,
            set=self._set,
            backend=self._backend,
            ticks_per_step=self._ticks,
            model=model,
        )
        self._last = self._session.observe()
        self._last_action = np.zeros(len(self._phys_low))
        return self._obs(self._last), self._info(self._last)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        if self._session is None or self._last is None:
            raise RuntimeError("call reset() before step()")
        a = self.physical_action(action)
        self._last_action = a
        if self._action_kind == "params":
            names = list(self._params)
            pins = {n: float(a[k]) for k, n in enumerate(names)}
            offsets = {n: float(a[len(names) + k]) for k, n in enumerate(self._inputs)}
            current = self._session.advance(pins, offsets)
        else:
            commands = {n: float(a[k]) for k, n in enumerate(self._joints)}
            current = self._session.advance(
                None, None, commands=commands, replace=self._joint_mode == "direct"
            )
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

    def _obs(self, o: Mapping[str, Any]) -> np.ndarray:
        if self._observation == "sensors":
            return np.asarray(o["inputs"], dtype=np.float64).copy()
        return np.concatenate(
            [
                np.asarray(o["qpos"], dtype=np.float64),
                np.asarray(o["qvel"], dtype=np.float64),
                np.asarray(o["velocity"], dtype=np.float64),
                np.asarray(o["contact"], dtype=np.float64),
            ]
        )

    def _info(self, o: Mapping[str, Any]) -> dict[str, Any]:
        return {
            "t": o["t"],
            "position": list(o["position"]),
            "rpy": list(o["rpy"]),
            "velocity": list(o["velocity"]),
            "contact": list(o["contact"]),
            "feet": [list(f) for f in o["feet"]],
            "qpos": np.asarray(o["qpos"]).copy(),
            "qvel": np.asarray(o["qvel"]).copy(),
            "outputs": np.asarray(o["outputs"]).copy(),
            "action": self._last_action.copy(),
            "action_low": self._phys_low.copy(),
            "action_high": self._phys_high.copy(),
            "model": dict(getattr(self, "_drawn", {})),
        }


def _robot_file(robot: str) -> dict[str, Any]:
    import tomllib

    with open(robot, "rb") as f:
        return tomllib.load(f)


# ---------------------------------------------------------------------- registered ids

#: id -> (circuit, robot folder): the four robots of the papers with their controllers.
ROBOTS = {
    "spinal/KimuraQuadruped-v0": ("std/robots/kimura_quadruped", "quadruped"),
    "spinal/CrabHexapod-v0": ("std/robots/crab_hexapod", "crab"),
    "spinal/Dacbot-v0": ("std/robots/dacbot_reflex", "dacbot"),
    "spinal/Amos-v0": ("std/robots/amos", "amos"),
}


def make_robot_env(robot_id: str, **kwargs: Any) -> RobotEnv:
    """The environment of a registered id (`gymnasium.make` calls this): joint-level residual
    actions on the paper's controller, unless `kwargs` say otherwise."""
    circuit, folder = ROBOTS[robot_id]
    kwargs.setdefault("action", "joints")
    return RobotEnv(circuit, spinal.robots.path(folder), **kwargs)


def register() -> None:
    """Registers the four robots' ids with Gymnasium (done on `import spinal`)."""
    for robot_id in ROBOTS:
        if robot_id not in gymnasium.registry:
            gymnasium.register(
                id=robot_id,
                entry_point="spinal.gym:make_robot_env",
                kwargs={"robot_id": robot_id},
                max_episode_steps=None,
            )


register()
