#!/usr/bin/env bash
# Regenerates every figure docs/model.md embeds, from sweeps and searches of diagrams/dlc.yaml
# (about a minute on 2 cores). Run from anywhere: bash docs/figures/regenerate.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
cargo build --release --quiet
blocksim=target/release/blocksim
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
figures=docs/figures

# one sweep per figure set: the passive and the MR car overlaid
sweep() {
    local name=$1
    shift
    "$blocksim" sweep diagrams/dlc.yaml --variant suspension=passive,mr --log none "$@" \
        --out "$work/$name" >/dev/null
}
sweep 40 --set speed_kmh=40
sweep 60 --set speed_kmh=60
sweep 60_hard --set speed_kmh=60 --set lane_change_length=25
for set in 40 60 60_hard; do
    for figure in trajectory roll rr_tire_deflection mr_current steering; do
        cp "$work/$set/figures/$figure.svg" "$figures/${figure}_$set.svg"
    done
done
sweep preview --set speed_kmh=55,60,62,65 --variant driver=preview
cp "$work/preview/figures/trajectory.svg" "$figures/trajectory_preview_driver.svg"

# the critical entry speeds, preview driver, both courses
search() {
    local name=$1
    shift
    "$blocksim" search diagrams/dlc.yaml --param speed_kmh --range 20,150 \
        --until "track.passed && contact_loss_s.rr == 0" --tol 0.1 \
        --variant driver=preview --variant suspension=passive,mr "$@" --out "$work/$name" >/dev/null
}
search iso3888_1
search iso3888_2 --set track.course=iso3888_2 --set driver.driver.course=iso3888_2
for course in iso3888_1 iso3888_2; do
    cp "$work/$course/search.svg" "$figures/critical_speed_$course.svg"
done
echo "wrote $(ls "$figures"/*.svg | wc -l) figures to $figures/"
