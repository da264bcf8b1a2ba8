"""Tunes Kimura's quadruped over several terrains at once (issue 28): every candidate runs one
trials campaign per terrain on the training seeds (campaign seed 1000, family F, sensor models
on), each with its own success condition, and is scored on the pooled table (`spinal tune` scores
one campaign; `spinal.Tuner` is its search, ask/tell).

    target/pyenv/bin/python scripts/tune-quadruped-terrains.py OUT_DIR [GENERATIONS]

Writes OUT_DIR/history.json (every candidate, its per-terrain rates under `rates`) after every
generation and OUT_DIR/best.toml (a `--set` file), through `spinal.tuning.pooled_search`. Check
the result on held-out seeds (2000, 3000) with `spinal trials`.
"""

import json
import os
import sys

import spinal
from spinal.tuning import pooled_search, split_model_values, start_values

CIRCUIT = "circuits/robots/kimura_quadruped.circuit"
ROBOT = "robots/quadruped/robot.toml"
SEED = 1000  # training seeds; the tests and the README's rates use 2000 and 3000
TRIALS = int(os.environ.get("TUNE_TRIALS", "6"))  # per terrain and candidate
STEP = float(os.environ.get("TUNE_STEP", "0.1"))  # of each range
FAMILY = [("mass", (0.85, 1.15)), ("friction", (0.6, 1.6)), ("strength", (0.85, 1.15)),
          ("pitch0", (-0.05, 0.05))]
UPRIGHT = "!fell && body_contact_s == 0"
TROT = ("phase_RF >= 0.35 && phase_RF <= 0.65 && phase_LH >= 0.35 && phase_LH <= 0.65 "
        "&& (phase_RH <= 0.15 || phase_RH >= 0.85)")
# terrain, success (the claims' conditions, docs/models.md §1.8)
TERRAINS = [
    ("flat", f"{UPRIGHT} && distance_m >= 5 && {TROT}"),
    ("rough:rms=0.01", f"{UPRIGHT} && distance_m >= 3"),
    ("steps:height=0.03", f"{UPRIGHT} && distance_m >= 5"),
    ("slope:deg=12", f"{UPRIGHT} && distance_m >= 3"),
]
PARAMS = {
    "tau": (0.03, 0.08), "tau_a": (0.3, 1.0), "u0": (0.5, 1.5), "p": (0.6, 2.0),
    "w_c": (0.4, 1.5), "k_tsr": (0.3, 2.0), "k_vsr": (0.0, 2.5), "k_fr": (0.0, 1.5),
    "k_er": (0.0, 4.0), "knee_stance": (0.0, 0.4), "knee_gain": (0.0, 1.2),
    "knee_offset": (0.2, 1.3),
    # model values of the robot file (`[values]`): the knee servos' PD gains
    "knee_kp": (1.0, 30.0), "knee_kv": (0.0, 2.0),
}
OBJECTIVE = "rate + median_distance_m / 50"


def main() -> None:
    out = sys.argv[1]
    generations = int(sys.argv[2]) if len(sys.argv) > 2 else 14

    def campaigns(candidate):
        params, values = split_model_values(ROBOT, candidate)
        return [(terrain, spinal.trials(CIRCUIT, ROBOT, trials=TRIALS, seed=SEED, duration=20.0,
                                        terrain=terrain, set=list(params.items()),
                                        model=values, vary=FAMILY, success=success)[0])
                for terrain, success in TERRAINS]

    # A small first step: the search refines the flat-ground controller.
    tuner = spinal.Tuner(list(PARAMS.items()), OBJECTIVE, seed=28, step=STEP,
                         start=start_values(CIRCUIT, ROBOT, list(PARAMS)))
    best = pooled_search(tuner, campaigns, generations, out,
                         "scripts/tune-quadruped-terrains.py")
    print(json.dumps(best, default=str))


if __name__ == "__main__":
    main()
