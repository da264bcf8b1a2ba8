"""spinal.sweep against `spinal sweep`, and the Matsuoka oscillation window (docs/models.md §1.7)."""

import subprocess
import time
import warnings

import numpy as np
import pytest

import spinal
from conftest import spinal_bin

MATSUOKA = "circuits/neurons/matsuoka.circuit"
METRICS = ["amplitude(torque) from 20000", "period(torque) from 20000"]


def test_sweep_matches_spinal_sweep_and_the_oscillation_window():
    c = spinal.compile(MATSUOKA, circuit="Matsuoka")
    # The values of `--set w_fe=-0.5:-5:46`, computed as the CLI does (a + (b - a) * k / (n - 1)).
    w = np.array([-0.5 + (-5.0 - -0.5) * k / 45 for k in range(46)])
    t0 = time.perf_counter()
    r = spinal.sweep(c, params={"w_fe": w}, steps=40000, metrics=METRICS)
    wall = time.perf_counter() - t0
    print(f"sweep: 46 instances x 40000 steps in {wall:.3f} s ({46 * 40000 / wall:.3e} steps/s)")
    out = subprocess.run(
        [spinal_bin(), "sweep", MATSUOKA, "--circuit", "Matsuoka", "--set", "w_fe=-0.5:-5:46",
         "--steps", "40000", "--metric", METRICS[0], "--metric", METRICS[1]],
        capture_output=True, text=True, check=True,
    ).stdout.strip().split("\n")
    ref = [[float(x) if x else np.nan for x in line.split(",")] for line in out[1:]]
    ref = np.array(ref)
    np.testing.assert_array_equal(r["w_fe"], ref[:, 1])
    np.testing.assert_array_equal(r[METRICS[0]], ref[:, 2])
    np.testing.assert_array_equal(r[METRICS[1]], ref[:, 3])
    # models.md §1.7: oscillation for 1 + tau/tau' < |w_fe| < 1 + beta, i.e. 1.07 .. 4.
    amp = r[METRICS[0]]
    inside = (np.abs(w) > 1.2) & (np.abs(w) < 3.8)
    outside = (np.abs(w) < 1.0) | (np.abs(w) > 4.2)
    assert np.all(amp[inside] > 1e-3)
    assert np.all(np.nan_to_num(amp[outside]) < 1e-6)
    # §1.6: at w_fe = -2 the period is 0.914 s = 1828 steps of 0.5 ms (within 1 %).
    k = int(np.argmin(np.abs(w + 2.0)))
    assert abs(r[METRICS[1]][k] - 1828) < 18.3
    assert r["errors"][METRICS[1]] is not None  # outside the window it cannot be measured


def test_sweep_is_the_same_on_one_thread_and_on_the_interpreter():
    w = np.linspace(-1.5, -3.0, 6)
    kw = dict(params={"w_fe": w, "tau": [0.04, 0.05]}, steps=8000, metrics=["period(torque) from 4000"])
    a = spinal.sweep(spinal.compile(MATSUOKA, circuit="Matsuoka"), threads=2, **kw)
    b = spinal.sweep(spinal.compile(MATSUOKA, circuit="Matsuoka", backend="interp"), threads=1, **kw)
    assert len(a["w_fe"]) == 12
    np.testing.assert_array_equal(a["tau"], np.tile([0.04, 0.05], 6))
    for k in ("w_fe", "tau", "period(torque) from 4000"):
        np.testing.assert_array_equal(a[k], b[k])


def test_lanes_of_one_kernel_match_one_instance_per_kernel_also_from_source_text():
    # Source text has no file: the lanes wrapper imports it from the circuit's own sources.
    src = (
        'import "std/neurons/matsuoka"\n'
        "circuit M {\n dt = 0.0005\n param w = -2.0\n node m = Matsuoka(w_fe = w) { dt = dt }\n"
        " output torque = m.torque\n}\n"
    )
    kw = dict(params={"w": np.linspace(-0.5, -4.5, 21)}, steps=6000,
              metrics=["amplitude(torque) from 3000", "final(m.u_e)"])
    for backend in ("jit", "interp"):
        c = spinal.compile(src, backend=backend)
        one = spinal.sweep(c, lanes=1, **kw)
        for lanes in (16, 5):
            with warnings.catch_warnings():
                warnings.simplefilter("error")  # a fall-back to one instance per kernel warns
                many = spinal.sweep(c, lanes=lanes, **kw)
            for k in ("w", *kw["metrics"]):
                np.testing.assert_array_equal(one[k], many[k])
    # A `dt` sweep cannot share one kernel: it says so and runs anyway.
    c = spinal.compile(src)
    with pytest.warns(RuntimeWarning, match="one instance per kernel"):
        r = spinal.sweep(c, params={"dt": [0.0005, 0.001]}, steps=100, metrics=["max(torque)"])
    assert len(r["dt"]) == 2
