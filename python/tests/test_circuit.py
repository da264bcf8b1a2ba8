"""spinal.compile, Circuit.run and Circuit.step against the `spinal` command line."""

import subprocess

import numpy as np
import pytest

import spinal
from conftest import spinal_bin


def spinal_run(*args: str) -> dict[str, np.ndarray]:
    out = subprocess.run(
        [spinal_bin(), "run", *args], capture_output=True, text=True, check=True
    ).stdout
    lines = out.strip().split("\n")
    header = lines[0].split(",")
    rows = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return {name: rows[:, k] for k, name in enumerate(header)}


def test_run_reproduces_spinal_run_bit_for_bit():
    c = spinal.compile("circuits/bench/quad4.circuit")
    trace = c.run(2000, set={"legs[0].tau": 0.3})
    ref = spinal_run("circuits/bench/quad4.circuit", "--steps", "2000", "--set", "legs[0].tau=0.3")
    assert set(trace) == {"t", "torque_lf", "torque_rf", "torque_rh", "torque_lh"}
    np.testing.assert_array_equal(trace["t"], ref["t"])
    for name in ["torque_lf", "torque_rf", "torque_rh", "torque_lh"]:
        np.testing.assert_array_equal(trace[name], ref[name])
    assert c.params["legs[0].tau"] == 0.3


def test_the_jit_and_the_interpreter_agree_and_step_equals_run():
    path = "circuits/robots/dacbot.circuit"
    jit = spinal.compile(path)
    interp = spinal.compile(path, backend="interp")
    a, b = jit.run(3000), interp.run(3000)
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    jit.reset()
    rows = np.array([jit.step() for _ in range(300)])
    names = [p["name"] for p in jit.outputs]
    for j, name in enumerate(names):
        np.testing.assert_array_equal(rows[:, j], a[name][:300])


def test_inputs_held_per_element_and_per_step(tmp_path):
    path = "circuits/robots/kimura_quadruped.circuit"
    c = spinal.compile(path)
    steps = 600
    gyro = np.linspace(-0.1, 0.1, steps)
    trace = c.run(steps, inputs={"hip": [0.1, 0.0, -0.1, 0.05], "gyro": gyro, "fz[2]": 30.0})
    csv = tmp_path / "inputs.csv"
    csv.write_text(
        "hip[0],hip[1],hip[2],hip[3],gyro,fz[2]\n"
        + "".join(f"0.1,0.0,-0.1,0.05,{float(p)!r},30.0\n" for p in gyro)
    )
    ref = spinal_run(path, "--steps", str(steps), "--inputs", str(csv))
    for name in ref:
        if name not in ("step",):
            np.testing.assert_array_equal(trace[name], ref[name], err_msg=name)
    plain = c.run(steps)
    assert not np.array_equal(plain["torque[0]"], trace["torque[0]"])


def test_held_inputs_alone_and_a_later_entry_for_the_same_element(tmp_path):
    path = "circuits/robots/kimura_quadruped.circuit"
    c = spinal.compile(path)
    steps = 500
    # Every input held: the run reads one row of inputs for all its steps.
    held = c.run(steps, inputs={"hip": [0.1, 0.0, -0.1, 0.05], "gyro": 0.02, "fz[2]": 30.0})
    csv = tmp_path / "held.csv"
    csv.write_text("hip[0],hip[1],hip[2],hip[3],gyro,fz[2]\n" + "0.1,0.0,-0.1,0.05,0.02,30.0\n" * steps)
    ref = spinal_run(path, "--steps", str(steps), "--inputs", str(csv))
    for name in ref:
        if name != "step":
            assert held[name].shape == (steps,)
            np.testing.assert_array_equal(held[name], ref[name], err_msg=name)
    # A per-step array for `hip`, then `hip[2]` held: the later entry wins for that element.
    per_step = np.tile([0.1, 0.0, 0.7, 0.05], (steps, 1))
    mixed = c.run(steps, inputs={"hip": per_step, "gyro": 0.02, "fz[2]": 30.0, "hip[2]": -0.1})
    for name in ref:
        if name != "step":
            np.testing.assert_array_equal(mixed[name], ref[name], err_msg=name)


def test_source_text_with_a_standard_library_import():
    src = """import "std/neurons/matsuoka"
circuit Two {
    dt = 0.0005
    node osc = Matsuoka()
    output y = osc.torque
}
"""
    c = spinal.compile(src)
    assert c.name == "Two"
    y = c.run(4000)["y"]
    assert np.all(np.isfinite(y)) and np.ptp(y[2000:]) > 0.1


def test_a_diagnostic_is_a_circuit_error_with_the_rendered_message():
    with pytest.raises(spinal.CircuitError) as e:
        spinal.compile("circuit A {\n    output y = z\n}\n")
    text = str(e.value)
    assert "error[E0201]: unknown name `z`" in text
    assert "did you mean" in text
    assert isinstance(e.value, ValueError)


def _compile_bad(_):
    spinal.compile("circuit A {\n    output y = z\n}\n")


def test_a_circuit_error_survives_pickling_and_another_process_with_its_type():
    import multiprocessing
    import pickle

    with pytest.raises(spinal.CircuitError) as e:
        _compile_bad(None)
    assert type(e.value).__module__ == "spinal" and spinal.CircuitError.__qualname__ == "CircuitError"
    again = pickle.loads(pickle.dumps(e.value))
    assert type(again) is spinal.CircuitError and str(again) == str(e.value)
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        with pytest.raises(spinal.CircuitError, match="unknown name `z`"):
            pool.map(_compile_bad, [0])


def test_unknown_names_raise_key_errors_with_a_hint():
    c = spinal.compile("circuits/robots/kimura_quadruped.circuit")
    with pytest.raises(KeyError, match="did you mean"):
        c.run(10, inputs={"gyroo": 0.1})
    with pytest.raises(KeyError, match="did you mean"):
        c.run(10, set={"k_tsrr": 1.0})
    with pytest.raises(ValueError, match="one per step"):
        c.run(10, inputs={"gyro": [0.1, 0.2]})


def test_a_non_finite_value_stops_the_run_at_its_step():
    c = spinal.compile("circuit Blow {\n    state x = 1\n    x(t+1) = x * 1e100\n    output y = x\n}\n")
    with pytest.raises(ValueError, match="at step 4"):
        c.run(100)


def test_a_non_finite_state_behind_the_outputs_is_found_at_its_step():
    # The outputs stay finite; the state `x` overflows at step 4 (states are scanned in
    # blocks, and the step is found by replaying the run).
    src = "circuit Hidden {\n    state x = 1\n    x(t+1) = x * 1e100\n    state n = 0\n    n(t+1) = n + 1\n    output y = n\n}\n"
    c = spinal.compile(src)
    with pytest.raises(ValueError, match=r"`x` became inf at step 4"):
        c.run(1000)


def test_array_ports_take_one_value_per_element_or_a_steps_by_elements_array():
    c = spinal.compile("circuits/robots/kimura_quadruped.circuit")
    held = c.run(4, inputs={"hip": [0.1, 0.0, -0.1, 0.05]})  # 4 steps, 4 elements: per element
    per_step = c.run(4, inputs={"hip": np.tile([0.1, 0.0, -0.1, 0.05], (4, 1))})
    for k in held:
        np.testing.assert_array_equal(held[k], per_step[k])
    with pytest.raises(ValueError, match="array port of 4 elements"):
        c.run(100, inputs={"hip": np.zeros(100)})
    c.reset()
    a = c.step({"hip": [0.1, 0.0, -0.1, 0.05]})
    np.testing.assert_array_equal(a, [held[p["name"]][0] for p in c.outputs])
