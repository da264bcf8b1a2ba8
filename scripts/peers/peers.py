#!/usr/bin/env python3
"""The peers of `spinal bench`: the benchmark circuits as gcc, numba and JAX users write them.

    python3 scripts/peers/peers.py quad4 --steps 2000000
    python3 scripts/peers/peers.py ring --n 1000 --steps 20000 --json

Each peer runs the same circuit (quad4, or the Matsuoka ring of N oscillators) with the same
forward Euler update, every operation in the order of Spinal's interpreter, over the whole run
in one call (the loop is the peer's own). Before it is timed, its first CHECK steps are compared
with `spinal run --backend interp` (the `spinal` of $SPINAL_BIN, else target/release/spinal,
else `spinal` on PATH): "bit for bit", or the largest difference. A peer whose package is not
installed is reported as such; the others still run. Figures: the median of --runs timed runs,
ns per step, after one untimed run (numba and JAX compile on their first call).

`spinal bench FILE --peers` runs this script and prints its figures beside its own.
"""

import argparse
import ctypes
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
CHECK = 2000

TAU, TAU_A, BETA, W_FE, U0, W_C, DT = 0.04, 0.6, 2.5, -2.0, 1.0, -2.0, 0.001


def spinal_bin():
    if os.environ.get("SPINAL_BIN"):
        return os.environ["SPINAL_BIN"]
    built = ROOT / "target" / "release" / "spinal"
    if built.exists():
        return str(built)
    return shutil.which("spinal")


def reference(circuit, n):
    """The interpreter's outputs for the first CHECK steps: a list of rows."""
    exe = spinal_bin()
    if exe is None:
        return None
    if circuit == "quad4":
        src = ROOT / "circuits" / "bench" / "quad4.circuit"
    else:
        text = (ROOT / "circuits" / "bench" / "ring1000.circuit").read_text()
        text = text.replace("const N = 1000", f"const N = {n}")
        tmp = Path(tempfile.mkdtemp()) / "ring.circuit"
        tmp.write_text(text)
        src = tmp
    out = subprocess.run(
        [exe, "run", str(src), "--steps", str(CHECK), "--backend", "interp"],
        check=True,
        capture_output=True,
        text=True,
        cwd=ROOT,
    ).stdout
    rows = [line.split(",") for line in out.strip().splitlines()[1:]]
    return [[float(x) for x in r[2:]] for r in rows]


def compare(trace, ref):
    """'bit for bit' or the largest absolute difference."""
    if ref is None:
        return "not checked (no spinal binary)"
    flat_ref = [x for row in ref for x in row]
    flat = list(trace)
    if len(flat) != len(flat_ref):
        return f"MISMATCH: {len(flat)} values against {len(flat_ref)}"
    worst = max(abs(a - b) for a, b in zip(flat, flat_ref))
    same = all(a == b and str(a) == str(b) for a, b in zip(flat, flat_ref))
    return "bit for bit" if same else f"max |diff| {worst:.3g}"


def timed(run, steps, runs):
    run(min(steps, 1000))  # compile / warm up
    times = []
    for _ in range(runs):
        t = time.perf_counter()
        run(steps)
        times.append((time.perf_counter() - t) / steps * 1e9)
    times.sort()
    m = len(times) // 2
    return times[m] if len(times) % 2 else 0.5 * (times[m - 1] + times[m])


# ---- gcc ----

def gcc_peer(circuit, n):
    cc = shutil.which("gcc")
    if cc is None:
        return None, "gcc"
    lib = Path(tempfile.mkdtemp()) / "peers.so"
    flags = ["-O3", "-march=native", "-ffp-contract=off", "-fno-fast-math", "-shared", "-fPIC"]
    subprocess.run([cc, *flags, "-o", str(lib), str(HERE / "peers.c")], check=True)
    so = ctypes.CDLL(str(lib))
    so.quad4_run.argtypes = [ctypes.c_size_t, ctypes.c_void_p, ctypes.c_void_p]
    so.ring_run.argtypes = [ctypes.c_size_t, ctypes.c_size_t, ctypes.c_void_p]
    so.ring_run.restype = ctypes.c_double
    if circuit == "quad4":
        last = (ctypes.c_double * 4)()

        def run(steps, trace=None):
            so.quad4_run(steps, trace, last)

        def check():
            t = (ctypes.c_double * (4 * CHECK))()
            run(CHECK, t)
            return list(t)
    else:

        def run(steps, trace=None):
            so.ring_run(n, steps, trace)

        def check():
            t = (ctypes.c_double * CHECK)()
            run(CHECK, t)
            return list(t)

    version = subprocess.run([cc, "-dumpfullversion"], capture_output=True, text=True).stdout
    return (run, check), f"gcc {version.strip()} -O3 -march=native"


# ---- numba ----

def numba_peer(circuit, n):
    try:
        import numba
        import numpy as np
    except ImportError:
        return None, "numba"

    @numba.njit(fastmath=False, cache=False)
    def quad4(steps, trace, record):
        ue = np.array([0.01, 0.02, 0.03, 0.04])
        uf = np.zeros(4)
        ve = np.zeros(4)
        vf = np.zeros(4)
        ye = np.zeros(4)
        yf = np.zeros(4)
        k1 = DT / TAU
        k2 = DT / TAU_A
        for t in range(steps):
            for i in range(4):
                ye[i] = 0.0 if 0.0 > ue[i] else ue[i]
                yf[i] = 0.0 if 0.0 > uf[i] else uf[i]
            for i in range(4):
                se = W_C * ye[(i + 3) & 3] + W_C * ye[(i + 1) & 3]
                due = (((-ue[i] + W_FE * yf[i]) - BETA * ve[i]) + U0) + se
                duf = ((-uf[i] + W_FE * ye[i]) - BETA * vf[i]) + U0
                ue[i] += k1 * due
                uf[i] += k1 * duf
                ve[i] += k2 * (-ve[i] + ye[i])
                vf[i] += k2 * (-vf[i] + yf[i])
            if record:
                for i in range(4):
                    trace[t * 4 + i] = -ue[i] + uf[i]
        return -ue[0] + uf[0]

    @numba.njit(fastmath=False, cache=False)
    def ring(n, steps, trace, record):
        ue = np.zeros(n)
        for i in range(n):
            ue[i] = 0.01 * ((i % 7) + 1)
        uf = np.zeros(n)
        ve = np.zeros(n)
        vf = np.zeros(n)
        ye = np.zeros(n)
        yf = np.zeros(n)
        k1 = DT / TAU
        k2 = DT / TAU_A
        for t in range(steps):
            for i in range(n):
                ye[i] = 0.0 if 0.0 > ue[i] else ue[i]
                yf[i] = 0.0 if 0.0 > uf[i] else uf[i]
            for i in range(n):
                l = n - 1 if i == 0 else i - 1
                r = 0 if i + 1 == n else i + 1
                se = W_C * ye[l] + W_C * ye[r]
                due = (((-ue[i] + W_FE * yf[i]) - BETA * ve[i]) + U0) + se
                duf = ((-uf[i] + W_FE * ye[i]) - BETA * vf[i]) + U0
                ue[i] += k1 * due
                uf[i] += k1 * duf
                ve[i] += k2 * (-ve[i] + ye[i])
                vf[i] += k2 * (-vf[i] + yf[i])
            if record:
                trace[t] = -ue[0] + uf[0]
        return -ue[0] + uf[0]

    empty = np.zeros(1)
    if circuit == "quad4":
        def run(steps):
            quad4(steps, empty, False)

        def check():
            t = np.zeros(4 * CHECK)
            quad4(CHECK, t, True)
            return t.tolist()
    else:
        def run(steps):
            ring(n, steps, empty, False)

        def check():
            t = np.zeros(CHECK)
            ring(n, CHECK, t, True)
            return t.tolist()

    return (run, check), f"numba {numba.__version__}"


# ---- JAX ----

def jax_peer(circuit, n):
    try:
        import jax
        import jax.numpy as jnp
    except ImportError:
        return None, "jax"
    jax.config.update("jax_enable_x64", True)
    k1, k2 = DT / TAU, DT / TAU_A
    m = 4 if circuit == "quad4" else n
    if circuit == "quad4":
        ue0 = jnp.array([0.01, 0.02, 0.03, 0.04])
    else:
        ue0 = jnp.array([0.01 * ((i % 7) + 1) for i in range(n)], dtype=jnp.float64)

    def step(s):
        ue, uf, ve, vf = s
        ye = jnp.where(0.0 > ue, 0.0, ue)
        yf = jnp.where(0.0 > uf, 0.0, uf)
        se = W_C * jnp.roll(ye, 1) + W_C * jnp.roll(ye, -1)
        due = (((-ue + W_FE * yf) - BETA * ve) + U0) + se
        duf = ((-uf + W_FE * ye) - BETA * vf) + U0
        return (ue + k1 * due, uf + k1 * duf, ve + k2 * (-ve + ye), vf + k2 * (-vf + yf))

    def torque(s):
        ue, uf, _, _ = s
        out = -ue + uf
        return out if circuit == "quad4" else out[:1]

    init = (ue0, jnp.zeros(m), jnp.zeros(m), jnp.zeros(m))

    @jax.jit
    def final(steps):
        s = jax.lax.fori_loop(0, steps, lambda _, s: step(s), init)
        return torque(s)

    @jax.jit
    def traced():
        def body(s, _):
            s = step(s)
            return s, torque(s)

        _, ys = jax.lax.scan(body, init, None, length=CHECK)
        return ys.reshape(-1)

    def run(steps):
        final(steps).block_until_ready()

    def check():
        return [float(x) for x in traced()]

    return (run, check), f"jax {jax.__version__} (x64)"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("circuit", choices=["quad4", "ring"])
    ap.add_argument("--n", type=int, default=1000, help="oscillators of the ring")
    ap.add_argument("--steps", type=int, default=None, help="steps per timed run")
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--json", action="store_true", help="one JSON object on stdout")
    a = ap.parse_args()
    if a.circuit == "ring" and a.n < 3:
        ap.error("--n must be at least 3")
    steps = a.steps or (2_000_000 if a.circuit == "quad4" else max(2_000, 20_000_000 // a.n))
    ref = reference(a.circuit, a.n)
    results = []
    for make in (gcc_peer, numba_peer, jax_peer):
        peer, label = make(a.circuit, a.n)
        if peer is None:
            results.append({"peer": label, "ns_per_step": None, "check": "not installed"})
            continue
        run, check = peer
        results.append(
            {"peer": label, "ns_per_step": timed(run, steps, a.runs), "check": compare(check(), ref)}
        )
    if a.json:
        print(json.dumps({"circuit": a.circuit, "n": a.n, "steps": steps, "peers": results}))
        return
    for r in results:
        ns = "—" if r["ns_per_step"] is None else f"{r['ns_per_step']:.2f} ns/step"
        print(f"  {r['peer']:<40} {ns:>16}   {r['check']}")


if __name__ == "__main__":
    sys.exit(main())
