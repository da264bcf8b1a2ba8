"""Long calls release the GIL and stop at Ctrl-C; offsets keep inputs inside their ports'
ranges (code review 2, R10)."""

import os
import signal
import threading
import time

import pytest

import spinal

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"
COUNTER = "circuit Count { state x = 0  x(t+1) = x + 1  output o = x }"


def ctrl_c_after(seconds):
    """Sends this process SIGINT from another thread: it only gets to run if the call in the
    main thread released the GIL. Python's own handler is installed first: a process started
    in the background by a shell without job control has SIGINT ignored, and Python keeps
    that."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    t = threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT))
    t.start()
    return t


def test_circuit_run_releases_the_gil_and_stops_at_ctrl_c_after_a_whole_step():
    c = spinal.compile(COUNTER)
    steps = 30_000_000
    timer = ctrl_c_after(0.05)
    start = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        c.run(steps)
    timer.join()
    done = c.state()["<tick>"]
    assert 0 < done < steps, done
    # Consistent: the counter is at its step, and the circuit goes on from there.
    assert c.state()["x"] == done
    assert c.step()[0] == done + 1
    assert time.monotonic() - start < 30


def test_simulate_stops_at_ctrl_c():
    timer = ctrl_c_after(0.5)
    with pytest.raises(KeyboardInterrupt):
        spinal.simulate(CIRCUIT, ROBOT, duration=600.0)
    timer.join()


def test_a_dt_that_changes_a_nodes_step_count_is_refused_and_nothing_changes():
    c = spinal.compile("""
circuit Clock { dt = 0.0005  state x = 0  d(x)/dt = 1  output o = x }
circuit R { dt = 0.001  node c = Clock() { dt = 0.0005 }  output tt = c.o }
""")
    with pytest.raises(ValueError, match="4 inner steps per step, but it was compiled for 2"):
        c.set_param("dt", 0.002)
    assert c.dt == 0.001
    c.run(10, set={"dt": 0.002, "c.dt": 0.001})
    assert c.dt == 0.002


def test_an_offset_input_stays_inside_its_ports_range():
    s = spinal.SimSession(CIRCUIT, ROBOT, duration=1.0, ticks_per_step=10)
    gyro = s.input_names.index("gyro")
    obs = s.advance(offsets={"gyro": 100.0})
    # kimura_quadruped.circuit: `input gyro ... range -50..50`
    assert obs["inputs"][gyro] == 50.0
    obs = s.advance(offsets={"gyro": -100.0})
    assert obs["inputs"][gyro] == -50.0
    s.close()
