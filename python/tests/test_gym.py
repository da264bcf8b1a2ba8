"""spinal.gym.RobotEnv: Gymnasium's environment checker, determinism, and the reward."""

from pathlib import Path

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import spinal
from spinal.gym import RobotEnv

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"


# The circuit's default: the tuned value (robots/quadruped/README.md).
K_TSR = spinal.compile(str(Path(__file__).parents[2] / CIRCUIT)).params["k_tsr"]


def make(**kw):
    return RobotEnv(CIRCUIT, ROBOT, params={"k_tsr": (0.5, 1.5)}, inputs={"gyro": (-0.05, 0.05)},
                    ticks_per_step=50, episode_s=2.0, **kw)


def test_the_gymnasium_checker_passes(recwarn):
    env = make()
    check_env(env, skip_render_check=True)
    env.close()
    for w in recwarn.list:
        print("checker warning:", w.message)


def test_runs_are_deterministic_and_walk_forward():
    env = make()
    action = np.array([K_TSR, 0.0])  # the tuned k_tsr, no gyro offset
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=1)
        assert obs.shape == env.observation_space.shape
        start_feet = info["feet"]
        rewards, done = [], False
        while not done:
            obs, reward, terminated, truncated, info = env.step(action)
            rewards.append(reward)
            done = terminated or truncated
        runs.append((np.array(rewards), obs, info["position"]))
        # Every foot's centre (robots/quadruped/robot.toml: LF, RF, LH, RH), and they walk forward.
        assert len(info["feet"]) == 4 and all(len(f) == 3 for f in info["feet"])
        assert all(b[0] > a[0] for a, b in zip(start_feet, info["feet"]))
    env.close()
    np.testing.assert_array_equal(runs[0][0], runs[1][0])
    np.testing.assert_array_equal(runs[0][1], runs[1][1])
    rewards = runs[0][0]
    assert len(rewards) == 39  # 2 s of 50-tick steps after reset's first period
    assert np.all(np.isfinite(rewards))
    # The quadruped walks forward (robots/quadruped/README.md): a positive mean speed.
    assert runs[0][2][0] > 0.0 and rewards[10:].mean() > 0.0


def test_an_action_changes_the_run():
    env = make()
    env.reset()
    for _ in range(10):
        a = env.step(np.array([K_TSR, 0.0]))[0]
    env.reset()
    for _ in range(10):
        b = env.step(np.array([0.5, 0.05]))[0]
    env.close()
    assert not np.array_equal(a, b)


def test_bad_actions_are_refused_at_construction():
    with pytest.raises(KeyError):
        RobotEnv(CIRCUIT, ROBOT, params={"nope": (0, 1)})
    with pytest.raises(ValueError):
        RobotEnv(CIRCUIT, ROBOT)


def test_a_runner_fault_terminates_the_episode():
    # A gain of 1e308 overflows a torque: the runner faults (no non-finite command reaches a
    # motor) and the episode is terminated, not truncated, with the fault in the report.
    env = RobotEnv(CIRCUIT, ROBOT, params={"k_tsr": (0.0, 1e308)}, ticks_per_step=50, episode_s=2.0)
    env.reset()
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(np.array([1e308]))
        if terminated or truncated:
            break
    env.close()
    assert terminated and not truncated
    assert "was inf" in info["report"]["fault"]


def test_rgb_array_frames_show_the_robot_move():
    # Issue 31: render_mode="rgb_array" as Gymnasium's MuJoCo environments: (H, W, 3) uint8.
    env = make(render_mode="rgb_array", width=240, height=180, camera="side")
    check_env(env, skip_render_check=False)
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (180, 240, 3) and first.dtype == np.uint8
    for _ in range(20):
        env.step(np.array([0.9277, 0.0]))
    later = env.render()
    assert later.shape == first.shape
    # 1 s of walking changes the picture (the side camera stands still).
    assert np.abs(later.astype(int) - first.astype(int)).sum(axis=2).__gt__(60).sum() > 500
    env.close()


def test_render_without_a_render_mode_returns_none():
    env = make()
    env.reset(seed=0)
    assert env.render() is None
    env.close()
