#!/usr/bin/env bash
# accuracy.sh SIM TRAVD SCENE WIDTH HEIGHT WORKDIR
# The bar: <= 5 % wrongly labelled cells and <= 1 % false-traversable.
set -euo pipefail
sim=$1 travd=$2 scene=$3 width=$4 height=$5 work=$6
rm -rf "$work"
mkdir -p "$work"
"$sim" --scene "$scene" --width "$width" --height "$height" --out "$work/seq" >"$work/sim.log"
"$travd" replay "$work/seq" --out "$work/map" --quiet
"$travd" score "$work/map/map.yaml" "$work/seq/groundtruth_map.yaml" --max-wrong-pct 5 --max-false-traversable-pct 1
