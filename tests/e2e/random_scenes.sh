#!/usr/bin/env bash
# random_scenes.sh SIM TRAVD WORKDIR [options]
# Accuracy over seeded random scenes (travd-sim --scene random): simulate each
# seed, replay it with `travd replay`, score it with `travd score`, and print
# one markdown row per scene, then the mean (of the per-scene percentages)
# and the worst scene per column.
#   --seeds A-B        layout (= noise) seeds, default 1-20
#   --size WxH         default 640x480
#   --frames N         default: the scene's whole drive (300 frames)
#   --max-mean-wrong P, --max-worst-wrong P, --max-mean-unknown P,
#   --max-worst-unknown P, --max-mean-ft-obstacles P, --max-worst-ft-obstacles P
#                      fail (exit 1) above these limits, in percent
# Each sequence is deleted once scored (a 640x480 drive is ~40 MB); the map
# and the ground truth stay in WORKDIR/seed_N/map.
# The 20-scene report is run by hand (README, "Test scenes and accuracy");
# ctest runs a 3-seed 320x240 version with limits (tests/e2e/CMakeLists.txt).
set -uo pipefail
sim=$1 travd=$2 work=$3
shift 3
first=1 last=20 size=640x480 frames=()
declare -A limit=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --seeds) first=${2%-*} last=${2#*-} ;;
    --size) size=$2 ;;
    --frames) frames=(--frames "$2") ;;
    --max-*) limit[${1#--max-}]=$2 ;;
    *) echo "random_scenes.sh: unknown option $1" >&2; exit 2 ;;
  esac
  shift 2
done
width=${size%x*} height=${size#*x}
rm -rf "$work" && mkdir -p "$work"
field() { sed -n "s/.* $1 \([0-9.]*\)%.*/\1/p" <<<"$2"; }

results=$work/results.tsv
: >"$results"
echo "| seed | cells | wrong | unknown | false-traversable of all | of obstacles | objects |"
echo "|---|---|---|---|---|---|---|"
for ((seed = first; seed <= last; ++seed)); do
  dir=$work/seed_$seed
  if ! "$sim" --scene random --seed "$seed" --width "$width" --height "$height" "${frames[@]}" --out "$dir/seq" \
    >"$dir.sim.log" 2>&1; then
    echo "FAIL seed $seed: travd-sim (see $dir.sim.log)"; exit 1
  fi
  if ! "$travd" replay "$dir/seq" --out "$dir/map" --quiet >"$dir.replay.log" 2>&1; then
    echo "FAIL seed $seed: travd replay (see $dir.replay.log)"; exit 1
  fi
  line=$("$travd" score "$dir/map/map.yaml" "$dir/seq/groundtruth_map.yaml" | tail -1)
  objects=$(sed -n 's/.*layout seed [0-9]*: \(.*\); seed.*/\1/p' "$dir/seq/depth.txt" | head -1)
  cells=$(sed -n 's/.*evaluated \([0-9]*\) cells.*/\1/p' <<<"$line")
  wrong=$(field wrong "$line") unknown=$(field unknown "$line")
  ft=$(field "false traversable" "$line") fto=$(field "false traversable of obstacles" "$line")
  if [[ -z $cells || -z $wrong || -z $unknown || -z $ft || -z $fto ]]; then
    echo "FAIL seed $seed: cannot read the score line: $line"; exit 1
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\n' "$seed" "$cells" "$wrong" "$unknown" "$ft" "$fto" >>"$results"
  echo "| $seed | $cells | $wrong % | $unknown % | $ft % | $fto % | ${objects:-?} |"
  cp "$dir"/seq/groundtruth_map.* "$dir/map/" && rm -rf "$dir/seq"  # keep the truth beside the map
done

# Mean and worst per column; then the limits.
summary=$(awk -F'\t' '{ for (c = 3; c <= 6; ++c) { s[c] += $c; if ($c > w[c]) w[c] = $c } n++ }
  END { printf "%.2f %.2f %.2f %.2f %.2f %.2f %.2f %.2f\n", s[3]/n, w[3], s[4]/n, w[4], s[5]/n, w[5], s[6]/n, w[6] }' \
  "$results")
read -r mw ww mu wu mf wf mo wo <<<"$summary"
echo "| mean | | $mw % | $mu % | $mf % | $mo % | |"
echo "| worst | | $ww % | $wu % | $wf % | $wo % | |"

failures=0
check() {  # name value
  local max=${limit[$1]:-}
  [[ -z $max ]] && return
  if awk -v v="$2" -v m="$max" 'BEGIN { exit !(v > m) }'; then
    echo "FAIL $1: $2 % exceeds the limit of $max %"; failures=$((failures + 1))
  fi
}
check mean-wrong "$mw"; check worst-wrong "$ww"; check mean-unknown "$mu"; check worst-unknown "$wu"
check mean-ft-obstacles "$mo"; check worst-ft-obstacles "$wo"
for key in "${!limit[@]}"; do
  case $key in mean-wrong | worst-wrong | mean-unknown | worst-unknown | mean-ft-obstacles | worst-ft-obstacles) ;;
    *) echo "random_scenes.sh: unknown limit --max-$key" >&2; exit 2 ;;
  esac
done
[[ $failures -eq 0 ]] && echo "random scenes $first-$last at $size: all checks passed"
exit $((failures > 0))
