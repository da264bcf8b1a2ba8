#!/usr/bin/env python3
"""Draws docs/pictures/scaling_ring.png from the two scaling tables of docs/performance.md
(the output of scripts/bench-scaling.sh pasted there): ns per oscillator-step against N, and
source-to-callable time split by stage against N. Usage: scripts/plot-scaling.py (matplotlib:
target/pyenv from scripts/setup.sh has it)."""
import pathlib
import re

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

root = pathlib.Path(__file__).resolve().parent.parent
text = (root / "docs/performance.md").read_text()
section = text.split("## Scaling with the node count", 1)[1].split("\n## ", 1)[0]


def tables(md):
    """Every Markdown table of `md` as (header, rows of floats)."""
    out, cur = [], None
    for line in md.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip("|").split("|")]
            if cur is None:
                cur = (cells, [])
            elif not set(cells[0]) <= set("-"):
                cur[1].append([float(re.sub(r"[^0-9.eE+-]", "", c)) for c in cells])
        elif cur is not None:
            out.append(cur)
            cur = None
    if cur is not None:
        out.append(cur)
    return out


(step_head, steps), (comp_head, comps) = tables(section)[:2]
n = [r[0] for r in steps]
fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
for name, style in [
    ("JIT", "o-"),
    ("JIT speed", "s-"),
    ("JIT spec. speed", "^-"),
    ("host AVX2", "k--"),
    ("host SSE2", "k:"),
]:
    col = step_head.index(name)
    a.plot(n, [r[col] / r[0] for r in steps], style, label=name)
a.set_xscale("log")
a.set_xlabel("oscillators N")
a.set_ylabel("ns per oscillator-step")
a.set_title("ring of N Matsuoka oscillators: stepping")
a.set_ylim(bottom=0)
a.grid(alpha=0.3)
a.legend()
cn = [r[0] for r in comps]
for name in ["parse", "lower", "check", "codegen plan", "Cranelift", "source to callable (ms)"]:
    col = comp_head.index(name)
    style = "k-" if name.startswith("source") else ".-"
    b.plot(cn, [r[col] for r in comps], style, label=name.replace(" (ms)", ""))
b.plot(cn, [5.0 * x / 1000 for x in cn], "r:", label="5 ms per 1,000 oscillators (target)")
b.set_xscale("log")
b.set_yscale("log")
b.set_xlabel("oscillators N")
b.set_ylabel("ms")
b.set_title("source to callable, by stage")
b.grid(alpha=0.3, which="both")
b.legend(fontsize=8)
fig.tight_layout()
out = root / "docs/pictures/scaling_ring.png"
fig.savefig(out, dpi=110)
print(out.relative_to(root))
