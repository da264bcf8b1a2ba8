"""The oscillation window of a Matsuoka half-centre (docs/models.md §1.7), swept from Python.

Run from the repository root (docs/python.md): python examples/python/sweep_matsuoka.py OUT.png
"""

import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import spinal

c = spinal.compile("circuits/neurons/matsuoka.circuit", circuit="Matsuoka")
w = np.linspace(-0.5, -5.0, 181)
r = spinal.sweep(c, params={"w_fe": w}, steps=40000,
                 metrics=["amplitude(torque) from 20000", "period(torque) from 20000"])
amp = r["amplitude(torque) from 20000"]
period_s = r["period(torque) from 20000"] * c.dt
# Near the window's edges a decaying ripple still has a period: show it only where it oscillates.
period_s[~(amp > 1e-3)] = np.nan

fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
a1.plot(-w, amp, ".-", ms=3)
a1.set_ylabel("amplitude of torque")
a1.set_title("Matsuoka half-centre: oscillation window (models.md §1.7)")
for x, label in [(1 + c.params["tau"] / c.params["tau_a"], "1 + τ/τ'"), (1 + c.params["beta"], "1 + β")]:
    for ax in (a1, a2):
        ax.axvline(x, color="grey", ls="--", lw=0.8)
    a1.annotate(label, (x, amp[np.isfinite(amp)].max() * 0.9), xytext=(4, 0),
                textcoords="offset points", fontsize=8)
a2.plot(-w, period_s, ".-", ms=3, color="tab:orange")
a2.set_ylabel("period (s)")
a2.set_xlabel("|w_fe|")
fig.tight_layout()
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "sweep_matsuoka.png", dpi=110)
print(f"{len(w)} instances; oscillating for |w_fe| in "
      f"{-w[amp > 1e-3].max():.3f} .. {-w[amp > 1e-3].min():.3f}")
