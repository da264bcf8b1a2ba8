"""spinal.gym: Gymnasium's environment checker (no warning), the registered ids, normalised
actions and their physical bounds, joint actions through the runner's guards, the full body
observation, seeded perturbations, a vector environment, and a short CMA-ES search that must
improve on the controller's default."""

from pathlib import Path
import warnings

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import spinal
from spinal.gym import ROBOTS, RobotEnv

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"


# The circuit's default: the tuned value (robots/quadruped/README.md).
K_TSR = spinal.compile(str(Path(__file__).parents[2] / CIRCUIT)).params["k_tsr"]


def make(**kw):
    return RobotEnv(CIRCUIT, ROBOT, params={"k_tsr": (0.5, 1.5)}, inputs={"gyro": (-0.05, 0.05)},
                    ticks_per_step=50, episode_s=2.0, **kw)


def normalised(env, physical):
    """The normalised action that stands for `physical` values."""
    low, high = env.unwrapped._phys_low, env.unwrapped._phys_high
    return (2.0 * (np.asarray(physical) - low) / (high - low) - 1.0).astype(np.float32)


def no_warnings(fn):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        fn()
    messages = [str(w.message) for w in caught]
    assert messages == [], messages


def test_the_gymnasium_checker_passes_without_a_warning():
    env = make()
    assert env.action_space.dtype == np.float32
    assert np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    assert np.all(np.isfinite(env.observation_space.low)) and np.all(np.isfinite(env.observation_space.high))
    no_warnings(lambda: check_env(env, skip_render_check=True))
    env.close()


def test_actions_map_onto_their_physical_bounds():
    env = make()
    _, info = env.reset(seed=0)
    np.testing.assert_array_equal(info["action_low"], [0.5, -0.05])
    np.testing.assert_array_equal(info["action_high"], [1.5, 0.05])
    np.testing.assert_allclose(env.physical_action(np.array([-1.0, 1.0])), [0.5, 0.05])
    np.testing.assert_allclose(env.physical_action(np.array([0.0, 0.0])), [1.0, 0.0])
    _, _, _, _, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
    np.testing.assert_allclose(info["action"], [1.5, -0.05])
    env.close()
    # In physical units when asked.
    raw = make(normalize_actions=False)
    np.testing.assert_allclose(raw.action_space.low, [0.5, -0.05], rtol=1e-6)
    raw.close()


def test_runs_are_deterministic_and_walk_forward():
    env = make()
    action = normalised(env, [K_TSR, 0.0])  # the tuned k_tsr, no gyro offset
    runs = []
    for _ in range(2):
        obs, info = env.reset(seed=1)
        assert obs.shape == env.observation_space.shape
        assert obs in env.observation_space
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


def test_reset_seeds_draw_perturbed_robots_and_sensor_noise():
    env = make(perturb={"mass": (0.8, 1.2), "friction": (0.7, 1.3)})
    action = normalised(env, [K_TSR, 0.0])

    def episode(seed):
        _, info = env.reset(seed=seed)
        xs = [env.step(action)[4]["position"][0] for _ in range(20)]
        return info["model"], xs

    m1, x1 = episode(3)
    m1b, x1b = episode(3)
    m2, x2 = episode(4)
    env.close()
    assert m1 == m1b and x1 == x1b  # the same seed: the same robot, noise and run
    assert m1 != m2 and x1 != x2
    assert 0.8 <= m1["mass"] <= 1.2 and 0.7 <= m1["friction"] <= 1.3 and "seed" in m1


def test_an_action_changes_the_run():
    env = make()
    env.reset(seed=0)
    for _ in range(10):
        a = env.step(normalised(env, [K_TSR, 0.0]))[0]
    env.reset(seed=0)
    for _ in range(10):
        b = env.step(normalised(env, [0.5, 0.05]))[0]
    env.close()
    assert not np.array_equal(a, b)


def test_bad_arguments_are_refused_at_construction():
    with pytest.raises(KeyError):
        RobotEnv(CIRCUIT, ROBOT, params={"nope": (0, 1)})
    with pytest.raises(ValueError):
        RobotEnv(CIRCUIT, ROBOT)
    with pytest.raises(ValueError, match="observation"):
        RobotEnv(CIRCUIT, ROBOT, params={"k_tsr": (0, 1)}, observation="pixels")
    with pytest.raises(KeyError, match="nope"):
        RobotEnv(CIRCUIT, ROBOT, action="joints", joints=["nope"])
    with pytest.raises(ValueError, match="limit"):
        RobotEnv(CIRCUIT, ROBOT, action="joints", joints=["pitch_estimate"])


def test_a_runner_fault_terminates_the_episode():
    # A gain of 1e308 overflows a torque: the runner faults (no non-finite command reaches a
    # motor) and the episode is terminated, not truncated, with the fault in the report.
    env = RobotEnv(CIRCUIT, ROBOT, params={"k_tsr": (0.0, 1e308)}, ticks_per_step=50, episode_s=2.0)
    env.reset(seed=0)
    for _ in range(40):
        _, _, terminated, truncated, info = env.step(np.array([1.0], dtype=np.float32))
        if terminated or truncated:
            break
    env.close()
    assert terminated and not truncated
    fault = info["report"]["fault"]
    assert "was inf" in fault or "was -inf" in fault, fault


def test_the_four_robots_are_registered_and_pass_the_checker():
    for robot_id in ROBOTS:
        assert robot_id in gymnasium.registry, robot_id
    env = gymnasium.make("spinal/KimuraQuadruped-v0", ticks_per_step=50, episode_s=2.0)
    no_warnings(lambda: check_env(env.unwrapped, skip_render_check=True))
    # Joint actions: a residual on every commanded output, within a quarter of its half span.
    torque = [n for n in env.unwrapped._joints if n.startswith("torque")]
    assert len(torque) == 4 and len(env.unwrapped._joints) == 8
    _, info = env.reset(seed=0)
    assert np.allclose(info["action_high"][:4], 0.25 * 5.0)  # torque limit -5..5
    env.close()


def test_a_zero_residual_is_the_controller_and_direct_commands_replace_it():
    # The controller alone: a gyro offset of exactly 0 (the middle of a symmetric range).
    plain = RobotEnv(CIRCUIT, ROBOT, inputs={"gyro": (-0.05, 0.05)}, ticks_per_step=50, episode_s=2.0)
    joints = RobotEnv(CIRCUIT, ROBOT, action="joints", ticks_per_step=50, episode_s=2.0)
    direct = RobotEnv(CIRCUIT, ROBOT, action="joints", joint_mode="direct", ticks_per_step=50,
                      episode_s=2.0)
    plain.reset(seed=5)
    joints.reset(seed=5)
    direct.reset(seed=5)
    zero = np.zeros(joints.action_space.shape, dtype=np.float32)
    for _ in range(10):
        a = plain.step(np.zeros(1, dtype=np.float32))[4]
        b = joints.step(zero)[4]
        # The largest direct command: every torque at +5 N*m, every knee at its upper limit.
        c = direct.step(np.ones(direct.action_space.shape, dtype=np.float32))[4]
    # Residual 0 changes nothing: the same run as the controller alone.
    assert a["position"] == b["position"]
    # Direct commands are what the runner is handed, in place of the circuit's: the action's
    # physical value (the runner's guards then act on them as on any command).
    for k, name in enumerate(direct.unwrapped._joints):
        assert c["outputs"][direct.unwrapped._output_index[name]] == c["action"][k], name
    with pytest.raises(ValueError, match="boolean"):
        direct._session.advance(None, None, commands={"stumbling[0]": 1.0}, replace=True)
    for env in (plain, joints, direct):
        env.close()


def test_the_full_observation_is_the_body_state():
    env = RobotEnv(CIRCUIT, ROBOT, action="joints", observation="full", ticks_per_step=50,
                   episode_s=2.0)
    obs, info = env.reset(seed=0)
    nq, nv = len(info["qpos"]), len(info["qvel"])
    assert obs.shape == (nq + nv + 3 + 4,) and obs in env.observation_space
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    speeds = []
    for _ in range(30):
        obs, _, terminated, truncated, info = env.step(zero)
        np.testing.assert_array_equal(obs[:nq], info["qpos"])
        np.testing.assert_array_equal(obs[nq:nq + nv], info["qvel"])
        speeds.append(obs[nq + nv])
        assert set(obs[nq + nv + 3:]) <= {0.0, 1.0}
    env.close()
    assert np.mean(speeds[10:]) > 0.0  # it walks forward


def test_a_vector_environment_steps_every_copy():
    envs = gymnasium.vector.SyncVectorEnv(
        [lambda: gymnasium.make("spinal/KimuraQuadruped-v0", ticks_per_step=50, episode_s=1.0)
         for _ in range(2)]
    )
    obs, _ = envs.reset(seed=[0, 1])
    assert obs.shape[0] == 2
    for _ in range(5):
        obs, rewards, terminated, truncated, _ = envs.step(envs.action_space.sample())
    assert rewards.shape == (2,) and np.all(np.isfinite(rewards))
    envs.close()


def test_a_short_cma_es_search_improves_on_the_default():
    """CMA-ES (PyPI `cma`) over two parameters of the controller, each candidate scored by the
    distance of one 2 s episode on the same seed: the best beats the circuit's defaults."""
    import cma  # python/requirements-test.txt
    compiled = spinal.compile(CIRCUIT)
    params = {"k_tsr": (0.2, 2.0), "tau": (0.03, 0.08)}
    env = RobotEnv(CIRCUIT, ROBOT, params=params, reward="distance", ticks_per_step=100,
                   episode_s=2.0)

    def walked(action):
        env.reset(seed=0)
        total, done = 0.0, False
        while not done:
            _, r, terminated, truncated, _ = env.step(np.asarray(action, dtype=np.float32))
            total += r
            done = terminated or truncated
        return total

    default = normalised(env, [compiled.params[n] for n in params])
    base = walked(default)
    es = cma.CMAEvolutionStrategy(list(default), 0.3,
                                  {"bounds": [-1, 1], "popsize": 6, "seed": 1, "verbose": -9})
    for _ in range(4):
        xs = es.ask()
        es.tell(xs, [-walked(x) for x in xs])
    best = -es.result.fbest
    env.close()
    assert best > base, (best, base)


def test_rgb_array_frames_show_the_robot_move():
    # Issue 31: render_mode="rgb_array" as Gymnasium's MuJoCo environments: (H, W, 3) uint8.
    # Through `gymnasium.make`, so that the checker also tries the other render modes.
    env = gymnasium.make("spinal/KimuraQuadruped-v0", render_mode="rgb_array", width=240,
                         height=180, camera="side", action="params", params={"k_tsr": (0.5, 1.5)},
                         inputs={"gyro": (-0.05, 0.05)}, ticks_per_step=50, episode_s=2.0)
    no_warnings(lambda: check_env(env.unwrapped, skip_render_check=False))
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (180, 240, 3) and first.dtype == np.uint8
    for _ in range(20):
        env.step(normalised(env, [K_TSR, 0.0]))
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
