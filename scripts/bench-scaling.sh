#!/usr/bin/env bash
# The scaling tables of docs/performance.md: the Matsuoka ring of circuits/bench/ring1000.circuit
# with N oscillators, `spinal bench --json` for each N (stepping and compile time), printed as
# Markdown rows. Usage: scripts/bench-scaling.sh [N...]  (default: 4 16 64 256 1000 4000 16000);
# PROCESSES=P sets `spinal bench --processes` (default 10: the median of ten processes).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release --quiet --bin spinal
spinal=target/release/spinal
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
sizes=("$@")
[ ${#sizes[@]} -gt 0 ] || sizes=(4 16 64 256 1000 4000 16000)
for n in "${sizes[@]}"; do
    sed "s/const N = 1000/const N = $n/" circuits/bench/ring1000.circuit > "$dir/ring$n.circuit"
    # About 2e7 oscillator-steps per timed run.
    steps=$(( 20000000 / n ))
    p=(--processes "${PROCESSES:-10}")
    "$spinal" bench "$dir/ring$n.circuit" --steps "$steps" --json "${p[@]}" > "$dir/$n.json"
    "$spinal" bench "$dir/ring$n.circuit" --steps "$steps" --json --opt-level speed "${p[@]}" > "$dir/$n.speed.json"
    # Compile times and IR size are reported by a single process.
    "$spinal" bench "$dir/ring$n.circuit" --steps 4 --runs 1 --json --processes 1 > "$dir/$n.compile.json"
done
python3 - "$dir" "${sizes[@]}" <<'EOF'
import json, sys
d, sizes = sys.argv[1], sys.argv[2:]
def f(x):
    return f"{x:,.1f}" if x >= 100 else f"{x:.2f}"
def med(a, k):
    """A figure of `spinal bench --json`: the median over the processes (one process: itself)."""
    v = a[k]
    return v["median"] if isinstance(v, dict) else v
print("| N | JIT | JIT speed | JIT spec. speed | per oscillator (speed) | interpreter | host AVX2 | host SSE2 | speed / AVX2 | speed / SSE2 |")
print("|---|---|---|---|---|---|---|---|---|---|")
for n in sizes:
    a = json.load(open(f"{d}/{n}.json")); b = json.load(open(f"{d}/{n}.speed.json"))
    host, sse = med(b, "ns_per_step_native_host"), med(b, "ns_per_step_native_host_sse2")
    jit = med(b, "ns_per_step_jit")
    print(f"| {int(n):,} | {f(med(a, 'ns_per_step_jit'))} | {f(jit)} | {f(med(b, 'ns_per_step_jit_specialized'))} | "
          f"{jit / int(n):.2f} | {f(med(a, 'ns_per_step_interp'))} | {f(host)} | {f(sse)} | "
          f"{jit / host:.2f} | {jit / sse:.2f} |")
print()
print("| N | parse | lower | check | codegen plan | codegen IR | Cranelift | source to callable (ms) | IR bytes per instance |")
print("|---|---|---|---|---|---|---|---|---|")
for n in sizes:
    a = json.load(open(f"{d}/{n}.compile.json")); c = a["compile_ms"]
    print(f"| {int(n):,} | {c['parse']:.2f} | {c['lower']:.2f} | {c['check']:.2f} | {c['codegen_plan']:.2f} | {c['codegen_ir']:.2f} | "
          f"{c['cranelift']:.2f} | {c['source_to_callable']:.1f} | {a['ir_bytes'] // int(n):,} |")
EOF
