"""spinal.trials: the same table as `spinal trials`, on any thread count and on Ray."""

import csv
import os
import signal
import subprocess

import numpy as np
import ray

import spinal
import spinal.ray as spinal_ray

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"
VARY = [("mass", (0.85, 1.15)), ("friction", (0.6, 1.6))]


def test_trials_from_python_are_the_command_lines_table():
    table, summary = spinal.trials(CIRCUIT, ROBOT, trials=4, duration=2.0, vary=VARY,
                                   compare=[("k_tsr", 0.0)], threads=2)
    one, _ = spinal.trials(CIRCUIT, ROBOT, trials=4, duration=2.0, vary=VARY,
                           compare=[("k_tsr", 0.0)], threads=1)
    for k in table:
        assert list(table[k]) == list(one[k]) or np.array_equal(table[k], one[k], equal_nan=True), k
    assert summary["base"]["trials"] == 4 and summary["paired"] is not None
    assert summary["base"]["successes"] == int(np.sum(table["success"][table_arm(table, "base")]))
    out = "target/trials-python.csv"
    subprocess.run([os.environ.get("SPINAL_BIN", "target/debug/spinal"), "trials", CIRCUIT,
                    "--robot", ROBOT, "--trials", "4", "--duration", "2", "--vary",
                    "mass=0.85..1.15", "--vary", "friction=0.6..1.6", "--compare", "k_tsr=0",
                    "--out", out], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert [float(r["distance_m"]) for r in rows] == list(table["distance_m"])
    assert [r["replay"] for r in rows] == table["replay"]


def test_columns_from_python_are_the_command_lines():
    speed = "distance_m / sim_time_s"
    table, _ = spinal.trials(CIRCUIT, ROBOT, trials=3, duration=3.0, vary=VARY,
                             columns=["pitch_std_rad", speed])
    assert np.allclose(table[speed], table["distance_m"] / 3.0, rtol=1e-9)
    out = "target/trials-python-columns.csv"
    subprocess.run([os.environ.get("SPINAL_BIN", "target/debug/spinal"), "trials", CIRCUIT,
                    "--robot", ROBOT, "--trials", "3", "--duration", "3", "--vary",
                    "mass=0.85..1.15", "--vary", "friction=0.6..1.6", "--column", "pitch_std_rad",
                    "--column", speed, "--out", out], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert [float(r["pitch_std_rad"]) for r in rows] == list(table["pitch_std_rad"])
    try:
        spinal.trials(CIRCUIT, ROBOT, trials=1, duration=1.0, columns=["max(a, b)"])
        raise AssertionError("a column with a comma was accepted")
    except ValueError as e:
        assert "comma" in str(e)


def table_arm(table, arm):
    return np.array([a == arm for a in table["arm"]])


TUNE = dict(params={"k_tsr": (0.5, 1.5), "w_c": (0.5, 1.0)},
            objective="rate + median_distance_m", generations=2, population=3, trials=2,
            duration=1.0, vary=[("mass", (0.9, 1.1))])


def test_ray_trials_and_tune_give_the_same_results_as_in_process():
    signal.alarm(600)
    try:
        local, _ = spinal.trials(CIRCUIT, ROBOT, trials=6, duration=2.0, vary=VARY)
        best, history = spinal.tune(CIRCUIT, ROBOT, **TUNE)
        ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR")
        try:
            remote = spinal_ray.trials(CIRCUIT, ROBOT, trials=6, tasks=3, duration=2.0,
                                       vary=VARY)
            ray_best, ray_history = spinal_ray.tune(CIRCUIT, ROBOT, tasks=2, **TUNE)
            # A circuit error in a task reaches the caller as `spinal.CircuitError`.
            bad = ray.remote(lambda: spinal.compile("circuit A {\n    output y = z\n}\n"))
            try:
                ray.get(bad.remote())
            except spinal.CircuitError as e:
                assert "unknown name `z`" in str(e)
            else:
                raise AssertionError("the task's circuit error was lost")
        finally:
            ray.shutdown()
    finally:
        signal.alarm(0)
    assert ray_history == history and ray_best == best
    for k in local:
        a, b = local[k], remote[k]
        if isinstance(a, np.ndarray):
            assert np.array_equal(a, b, equal_nan=True), k
        else:
            assert list(a) == list(b), k


def test_model_perturbations_and_grids_from_python():
    plain = spinal.simulate(CIRCUIT, ROBOT, duration=2.0)
    heavy = spinal.simulate(CIRCUIT, ROBOT, duration=2.0, model={"mass": 1.2, "sensor_noise": 0})
    same = spinal.simulate(CIRCUIT, ROBOT, duration=2.0, model={"mass": 1.0})
    assert same["distance_m"] == plain["distance_m"]
    assert heavy["distance_m"] != plain["distance_m"]
    s = spinal.SimSession(CIRCUIT, ROBOT, duration=0.5, model={"push": "-20@0.1:0.1"})
    s.close()
    table, summary = spinal.trials(CIRCUIT, ROBOT, trials=4, duration=1.0,
                                   grid=[("mass", [0.9, 1.1]), ("friction", [0.8, 1.2])])
    assert list(table["mass"]) == [0.9, 0.9, 1.1, 1.1]
    assert list(table["friction"]) == [0.8, 1.2, 0.8, 1.2]
    assert summary["base"]["trials"] == 4
    try:
        spinal.simulate(CIRCUIT, ROBOT, duration=1.0, model={"mas": 1.1})
    except ValueError as e:
        assert "did you mean `mass`" in str(e)
    else:
        raise AssertionError("an unknown model key was accepted")


def test_tune_from_python_is_the_command_lines_search():
    best, history = spinal.tune(CIRCUIT, ROBOT, **TUNE)
    assert len(history) == 6 and best["score"] == max(h["score"] for h in history)
    out = "target/tune-python.csv"
    subprocess.run([os.environ.get("SPINAL_BIN", "target/debug/spinal"), "tune", CIRCUIT,
                    "--robot", ROBOT, "--param", "k_tsr=0.5..1.5", "--param", "w_c=0.5..1.0",
                    "--objective", "rate + median_distance_m", "--generations", "2",
                    "--population", "3", "--trials", "2", "--duration", "1", "--vary",
                    "mass=0.9..1.1", "--out", out], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert [float(r["k_tsr"]) for r in rows] == [h["params"]["k_tsr"] for h in history]
    assert [float(r["score"]) for r in rows] == [h["score"] for h in history]
    # Mistakes are errors that say what is wrong.
    for bad, said in [({"params": {"k_tsr": (2.0, 1.0)}}, "lo < hi"),
                      ({"objective": "rat"}, "no summary field `rat`")]:
        try:
            spinal.tune(CIRCUIT, ROBOT, **{**TUNE, **bad})
        except ValueError as e:
            assert said in str(e), e
        else:
            raise AssertionError(f"{bad} was accepted")


def test_model_values_are_tuned_from_python_as_on_the_command_line():
    values = spinal.model_values(ROBOT)
    assert values["knee_kp"]["default"] == 5.0 and values["knee_kp"]["range"] == (1.0, 30.0)
    args = dict(params={"k_tsr": (0.5, 1.5), "knee_kp": (3.0, 12.0)},
                objective="rate + median_distance_m", generations=1, population=3, trials=2,
                duration=1.0, step=0.2)
    best, history = spinal.tune(CIRCUIT, ROBOT, **args)
    out = "target/tune-values.csv"
    subprocess.run([os.environ.get("SPINAL_BIN", "target/debug/spinal"), "tune", CIRCUIT,
                    "--robot", ROBOT, "--param", "k_tsr=0.5..1.5", "--param", "knee_kp=3..12",
                    "--objective", "rate + median_distance_m", "--generations", "1",
                    "--population", "3", "--trials", "2", "--duration", "1", "--step", "0.2",
                    "--out", out], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert [float(r["knee_kp"]) for r in rows] == [h["params"]["knee_kp"] for h in history]
    assert [float(r["score"]) for r in rows] == [h["score"] for h in history]
    # The model value reaches the runs: a candidate's distance is the one its value gives.
    h = history[0]["params"]
    table, _ = spinal.trials(CIRCUIT, ROBOT, trials=2, duration=1.0,
                             set=[("k_tsr", h["k_tsr"])], model={"knee_kp": h["knee_kp"]})
    median = float(np.median(table["distance_m"]))
    assert abs(median - history[0]["summary"]["median_distance_m"]) < 1e-12


def test_fixed_commands_and_sensor_faults_from_python_are_the_command_lines():
    dac, tread = "circuits/robots/dacbot.circuit", "robots/dacbot/treadmill.toml"
    kw = dict(trials=2, duration=6.0, fixed=[("actuator/belt", -0.15)],
              sensor_faults=["piezo_l=4095@3"], set=[("use_cpg", 1.0)])
    table, _ = spinal.trials(dac, tread, **kw)
    assert all("--fixed actuator/belt=-0.15" in r and "--sensor-fault piezo_l=4095.0@3.0" in r
               for r in table["replay"])
    assert np.all(np.isfinite(table["distance_after_fault_m"]))
    assert "first_onset_s_enable" in table and "idle_share" in table
    out = "target/trials-python-fixed.csv"
    subprocess.run([os.environ.get("SPINAL_BIN", "target/debug/spinal"), "trials", dac,
                    "--robot", tread, "--trials", "2", "--duration", "6", "--fixed",
                    "actuator/belt=-0.15", "--sensor-fault", "piezo_l=4095@3", "--set",
                    "use_cpg=1", "--out", out], check=True, capture_output=True)
    with open(out) as f:
        rows = list(csv.DictReader(f))
    assert [float(r["distance_after_fault_m"]) for r in rows] == list(
        table["distance_after_fault_m"])
    at_rest, _ = spinal.trials(dac, tread, **{**kw, "fixed": [("actuator/belt", 0.0)]})
    assert list(at_rest["distance_m"]) != list(table["distance_m"])
    try:
        spinal.trials(dac, tread, **{**kw, "sensor_faults": ["piezo_l=4095"]})
        raise AssertionError("a fault without a time was accepted")
    except ValueError as e:
        assert "PORT=VALUE@T" in str(e)
