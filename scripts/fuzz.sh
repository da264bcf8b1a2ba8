#!/usr/bin/env bash
# Runs one cargo-fuzz target for a number of seconds, on stable Rust (no sanitizer: `-s none`).
#
#   scripts/fuzz.sh TARGET SECONDS [extra libFuzzer flags...]
#
# Targets: parse, front_end, jit_vs_interp, instantiate, udp_frame, manifest (fuzz/fuzz_targets/). The
# corpus (fuzz/corpus/TARGET, not committed) is seeded from the circuit library, the test
# fixtures and the examples; fuzz/regressions/TARGET holds every minimized input that once found
# a bug, replayed by the test suite. A crash is written to fuzz/artifacts/TARGET/; minimize it
# with `cargo fuzz tmin -s none TARGET FILE` and keep the result in fuzz/regressions/TARGET/.
set -euo pipefail
cd "$(dirname "$0")/.."
target=${1:?usage: scripts/fuzz.sh TARGET SECONDS}
seconds=${2:?usage: scripts/fuzz.sh TARGET SECONDS}
shift 2

if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --version 0.13.2 --locked
fi

corpus=fuzz/corpus/$target
mkdir -p "$corpus" "fuzz/regressions/$target"
case $target in
    parse | front_end | jit_vs_interp | instantiate)
        find circuits tests/fixtures examples -name '*.circuit' -size -4k | while read -r f; do
            cp "$f" "$corpus/seed-$(echo "$f" | tr '/' '_')"
        done
        if [ -d "fuzz/seeds/$target" ]; then cp fuzz/seeds/"$target"/* "$corpus/"; fi
        ;;
    manifest)
        for f in examples/*.toml; do cp "$f" "$corpus/seed-$(basename "$f")"; done
        ;;
    udp_frame) cp fuzz/seeds/udp_frame/* "$corpus/" ;;
    *) echo "unknown target $target" >&2; exit 2 ;;
esac

exec cargo fuzz run -s none "$target" "$corpus" "fuzz/regressions/$target" -- \
    -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=4096 -print_final_stats=1 "$@"
