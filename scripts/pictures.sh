#!/usr/bin/env bash
# Regenerates docs/pictures/: a plot of every library circuit (run with its defaults), a gait
# diagram and a short walk (GIF, rendered headless) of every simulated robot, the graph of every
# robot controller, and a robustness map of the quadruped. Usage: scripts/pictures.sh  (builds the release binary).
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build --release -q -p spinal-cli
spinal=target/release/spinal
out=docs/pictures
mkdir -p "$out"
steps_of() {
    case "$1" in
        matsuoka|quad4|ring1000) echo 8000 ;;
        hopf) echo 4000 ;;
        adaptive_so2) echo 30000 ;;
        *) echo 1500 ;;
    esac
}
for f in circuits/neurons/*.circuit circuits/modules/*.circuit circuits/bench/*.circuit; do
    name=$(basename "$f" .circuit)
    "$spinal" plot "$f" --steps "$(steps_of "$name")" -o "$out/$name.svg"
done
"$spinal" plot circuits/neurons/hopf.circuit --steps 4000 --xy x,y -o "$out/hopf_portrait.svg"
for c in kimura_quadruped dacbot crab_hexapod amos; do
    "$spinal" graph "circuits/robots/$c.circuit" -o "$out/${c}_graph.svg"
done
"$spinal" graph circuits/bench/quad4.circuit --expand -o "$out/quad4_graph_expanded.svg"
rec=$(mktemp)
trap 'rm -f "$rec"' EXIT
sim() {
    local name=$1 circuit=$2 robot=$3
    shift 3
    "$spinal" sim "$circuit" --robot "$robot" --record "$rec" "$@" > /dev/null
    "$spinal" plot "$rec" --gait -o "$out/${name}_gait.svg"
}
sim quadruped circuits/robots/kimura_quadruped.circuit robots/quadruped/robot.toml --duration 5
sim dacbot circuits/robots/dacbot_reflex.circuit robots/dacbot/robot.toml --duration 5
sim crab circuits/robots/crab_hexapod.circuit robots/crab/robot.toml --duration 8
sim amos circuits/robots/amos.circuit robots/amos/robot.toml --duration 8 --set force_p=4
# Each robot's default walk, filmed (docs/simulation.md, "Video"); each GIF stays under 2 MB.
walk() {
    local name=$1 circuit=$2 robot=$3
    shift 3
    "$spinal" sim "$circuit" --robot "$robot" --video "$out/${name}.gif" --video-size 360x270 "$@" > /dev/null
}
walk quadruped_walk circuits/robots/kimura_quadruped.circuit robots/quadruped/robot.toml --duration 6 --fps 20
walk dacbot_walk circuits/robots/dacbot_reflex.circuit robots/dacbot/robot.toml --duration 6 --fps 20
walk crab_books circuits/robots/crab_hexapod.circuit robots/crab/robot.toml --terrain books --duration 15 --fps 10
walk amos_wall circuits/robots/amos.circuit robots/amos/robot.toml --terrain wall --set force_p=4 \
    --duration 16 --video-from 4 --fps 10
# The quadruped over a grid of mass and friction (docs/robustness.md).
trials=$(mktemp --suffix=.csv)
"$spinal" trials circuits/robots/kimura_quadruped.circuit --robot robots/quadruped/robot.toml \
    --trials 49 --grid mass=0.85:1.15:7 --grid friction=0.6:1.6:7 --duration 10 \
    --success '!fell && body_contact_s == 0' --out "$trials" > /dev/null
"$spinal" plot "$trials" -o "$out/quadruped_map.png"
rm -f "$trials"
# Hot reload while the quadruped walks: k_tsr halved at tick 10000 (docs/hot-reload.md).
tuned=$(mktemp --suffix=.circuit)
sed 's/param k_tsr = 0.7229/param k_tsr = 0.3614/' circuits/robots/kimura_quadruped.circuit > "$tuned"
"$spinal" sim circuits/robots/kimura_quadruped.circuit --robot robots/quadruped/robot.toml --duration 20 \
    --swap-to "$tuned@10000" --record "$rec" > /dev/null 2>&1
rm -f "$tuned"
"$spinal" plot "$rec" --columns 'torso_x;hip[0],hip[1];torque[0],torque[1]' -o "$out/hot_reload_quadruped.svg"
echo "wrote $(ls "$out" | wc -l) pictures into $out"
