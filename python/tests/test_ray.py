"""spinal.ray.sweep_sim on a local Ray cluster (two workers) against the in-process sweep."""

import signal
import time

import ray

import spinal.ray as spinal_ray

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"
# Values around the tuned controller (robots/quadruped/README.md), each a different walk
PARAMS = {"k_tsr": [0.7229, 0.9], "w_c": [0.8, 0.838]}


def test_ray_sweep_equals_the_local_sweep():
    signal.alarm(600)  # bounded: the whole test, Ray's start-up included
    try:
        t0 = time.perf_counter()
        local = spinal_ray.sweep_sim_local(CIRCUIT, ROBOT, PARAMS, duration=3.0)
        t_local = time.perf_counter() - t0
        ray.init(num_cpus=2, include_dashboard=False, logging_level="ERROR",
                 runtime_env={"env_vars": {"RAY_DEDUP_LOGS": "0"}})
        try:
            t1 = time.perf_counter()
            remote = spinal_ray.sweep_sim(CIRCUIT, ROBOT, PARAMS, duration=3.0)
            t_ray = time.perf_counter() - t1
        finally:
            ray.shutdown()
    finally:
        signal.alarm(0)
    print(f"4 closed-loop runs of 3 s: in-process {t_local:.2f} s, Ray (2 workers) {t_ray:.2f} s")
    assert [r["params"] for r in remote] == [r["params"] for r in local]
    for a, b in zip(remote, local):
        for k in ("distance_m", "mean_speed_mps", "fell", "sim_time_s"):
            assert a["report"][k] == b["report"][k], k
        assert a["report"] == {**b["report"], "timing": a["report"]["timing"]}
    speeds = [r["report"]["mean_speed_mps"] for r in local]
    assert len(set(speeds)) == 4  # the parameters reach the circuit
