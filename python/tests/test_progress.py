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


def test_a_raising_callback_stops_a_sweep_and_trials_early():
    """The workers take no further item once the callback has raised: a sweep that would run
    for minutes, and a campaign of a thousand trials, end within seconds of the first report."""
    import time

    def boom(done, total):
        raise RuntimeError("enough")

    c = spinal.compile("circuits/neurons/matsuoka.circuit", circuit="Matsuoka")
    start = time.monotonic()
    with pytest.raises(RuntimeError, match="enough"):
        # 10^6 sets of 20,000 steps: minutes of work on two cores.
        spinal.sweep(c, params={"w_fe": np.linspace(-0.5, -5, 1_000_000)}, steps=20000,
                     metrics=["amplitude(torque) from 10000"], progress=boom)
    assert time.monotonic() - start < 20

    start = time.monotonic()
    with pytest.raises(RuntimeError, match="enough"):
        spinal.trials(CIRCUIT, ROBOT, trials=1000, duration=2.0, progress=boom)
    assert time.monotonic() - start < 30


def test_ctrl_c_stops_a_sweep_without_a_callback():
    """SIGINT during a long sweep (no `progress=`) ends it with KeyboardInterrupt in seconds."""
    import signal
    import subprocess
    import sys

    script = (
        "import numpy as np, spinal\n"
        "c = spinal.compile('circuits/neurons/matsuoka.circuit', circuit='Matsuoka')\n"
        "print('running', flush=True)\n"
        "spinal.sweep(c, params={'w_fe': np.linspace(-0.5, -5, 1_000_000)}, steps=20000,\n"
        "             metrics=['amplitude(torque) from 10000'])\n"
        "print('finished', flush=True)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "running"
        import time
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=30)
    finally:
        p.kill()
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
