"""`progress=` on the long calls: a callable hears of the work as it is done (on the caller's
thread, the numbers rising to the total), True draws a bar on stderr, and an exception the
callback raises comes out of the call."""

import numpy as np
import pytest

import spinal

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"


def recorder():
    calls = []
    return calls, lambda done, total: calls.append((done, total))


def test_sweep_trials_simulate_and_tune_report_progress():
    calls, cb = recorder()
    c = spinal.compile("circuits/neurons/matsuoka.circuit", circuit="Matsuoka")
    spinal.sweep(c, params={"w_fe": np.linspace(-0.5, -5, 40)}, steps=20000,
                 metrics=["amplitude(torque) from 10000"], progress=cb)
    assert calls and calls[-1] == (40, 40), calls
    assert all(a[0] <= b[0] for a, b in zip(calls, calls[1:]))

    calls, cb = recorder()
    spinal.trials(CIRCUIT, ROBOT, trials=3, duration=1.0, compare=[("k_tsr", 0.0)], progress=cb)
    # Counted in trials: a paired trial (both arms) is one.
    assert calls[-1] == (3, 3) and all(t == 3 for _, t in calls), calls

    calls, cb = recorder()
    spinal.simulate(CIRCUIT, ROBOT, duration=2.0, progress=cb)
    assert calls[-1] == (2.0, 2.0) and len(calls) >= 4, calls
    assert all(0 < d <= 2.0 for d, _ in calls)

    calls, cb = recorder()
    spinal.tune(CIRCUIT, ROBOT, params={"k_tsr": (0.5, 1.5)}, objective="rate + median_distance_m",
                generations=2, population=3, trials=2, duration=0.5, progress=cb)
    assert [d for d, _ in calls] == [1, 2, 3, 4, 5, 6] and calls[-1][1] == 6, calls


def test_a_bar_and_a_failing_callback(capsys):
    spinal.simulate(CIRCUIT, ROBOT, duration=1.0, progress=True)
    assert "simulate" in capsys.readouterr().err

    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        spinal.simulate(CIRCUIT, ROBOT, duration=1.0, progress=boom)
    with pytest.raises(TypeError, match="progress"):
        spinal.simulate(CIRCUIT, ROBOT, duration=1.0, progress="yes")
