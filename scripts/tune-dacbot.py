"""Tunes DACBOT's body (issue 29): the model values of its robot files (ankle spring and damper,
the DC motors' gains and back-EMF brakes, the boom's pitch spring), never the reflex network.
Every candidate runs, on the training seeds (campaign seed 1000, family F, sensor models on):

* one campaign on flat ground under the boom, success = the claim's walk (no fall, >= 4 m in
  30 s, flight share <= 5 %, each foot's duty 0.45-0.70, the right foot's lift-off 0.4-0.6 of a
  cycle after the left's) with a passive share (`idle_share`) of 22-42 % (claim S2-5);
* one campaign on the treadmill per belt speed (0.09 / 0.15 / 0.23 m/s), success = no fall, a
  walk (flight share <= 5 %) and the stepping rate from the hip oscillation within 25 % of the
  paper's 6 / 7 / 8 cycles per 300 steps (docs/models.md §3.7 claim 4);

and is scored on the pooled table (`spinal.Tuner`, ask/tell).

    target/pyenv/bin/python scripts/tune-dacbot.py OUT_DIR [GENERATIONS]

Writes OUT_DIR/history.json after every generation and OUT_DIR/best.toml. Check the result on
held-out seeds (2000, 3000) with `spinal trials`.
"""

import json
import os
import sys

import spinal
from spinal.tuning import pooled_search, split_model_values

CIRCUIT = "circuits/robots/dacbot_reflex.circuit"
BOOM = "robots/dacbot/robot.toml"
TREADMILL = "robots/dacbot/treadmill.toml"
SEED = 1000  # training seeds; the tests and the README's rates use 2000 and 3000
TRIALS = int(os.environ.get("TUNE_TRIALS", "8"))  # flat ground, per candidate
TRIALS_BELT = int(os.environ.get("TUNE_TRIALS_BELT", "2"))  # per belt speed and candidate
STEP = float(os.environ.get("TUNE_STEP", "0.15"))
FAMILY = [("mass", (0.85, 1.15)), ("friction", (0.6, 1.6)), ("strength", (0.85, 1.15)),
          ("height0", (0.0, 0.01))]
WALK = ("!fell && distance_m >= 4 && flight_share <= 0.05 && duty_left >= 0.45 && "
        "duty_left <= 0.7 && duty_right >= 0.45 && duty_right <= 0.7 && phase_right >= 0.4 && "
        "phase_right <= 0.6")
# claim S2-5: all four voltages zero for about 32 % of the gait, here 22-42 %
PASSIVE = "idle_share >= 0.22 && idle_share <= 0.42"
# belt speed (m/s, negative: against the walker), the paper's cycles per 300 steps
BELTS = [(-0.09, 6.0), (-0.15, 7.0), (-0.23, 8.0)]
PARAMS = {
    "ankle_k": (0.1, 3.0), "ankle_d": (0.0, 0.5), "hip_gain": (0.3, 1.5),
    "hip_brake": (0.0, 0.3), "knee_gain": (0.2, 1.2), "knee_brake": (0.0, 0.1),
    "boom_k": (0.5, 10.0), "boom_mass": (0.0, 0.6), "boom_damping": (0.0, 10.0),
}
# the robot files' defaults (the flat-ground tuning of issue 29)
START = {"ankle_k": 0.9561, "ankle_d": 0.0877, "hip_gain": 0.8392, "hip_brake": 0.1648,
         "knee_gain": 0.9236, "knee_brake": 0.0278, "boom_k": 1.6147, "boom_mass": 0.4052,
         "boom_damping": 2.3291}
OBJECTIVE = "rate"


def rate_band(cycles: float) -> str:
    return (f"!fell && flight_share <= 0.05 && joint_cycles_per_300_ticks >= {0.75 * cycles} && "
            f"joint_cycles_per_300_ticks <= {1.25 * cycles}")


def main() -> None:
    out = sys.argv[1]
    generations = int(sys.argv[2]) if len(sys.argv) > 2 else 12

    def campaign(robot, values, n, success, fixed=None):
        table, _ = spinal.trials(CIRCUIT, robot, trials=n, seed=SEED, duration=30.0,
                                 model=values, vary=FAMILY, success=success, fixed=fixed)
        return table

    def campaigns(candidate):
        _, values = split_model_values(BOOM, candidate)
        runs = [("flat", BOOM, TRIALS, f"{WALK} && {PASSIVE}", None)] + [
            (f"belt {-v}", TREADMILL, TRIALS_BELT, rate_band(c), [("actuator/belt", v)])
            for v, c in BELTS]
        return [(name, campaign(robot, values, n, success, fixed))
                for name, robot, n, success, fixed in runs]

    tuner = spinal.Tuner(list(PARAMS.items()), OBJECTIVE, seed=29, step=STEP, start=START)
    best = pooled_search(tuner, campaigns, generations, out, "scripts/tune-dacbot.py")
    print(json.dumps(best, default=str))


if __name__ == "__main__":
    main()
