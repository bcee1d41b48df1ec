#!/usr/bin/env bash
# accuracy.sh SIM TRAVD SCENE WIDTH HEIGHT WORKDIR README ROW [CONFIG]
# Simulates SCENE, replays it with `travd replay` and scores the map. Two bars:
#  * the issue's: <= 5 % wrongly labelled cells and <= 1 % false-traversable;
#  * the README's own figures (issue 9): each scene within a margin of its row
#    ROW of README's accuracy table, either way, so that a change which makes
#    the map worse fails here rather than only in a unit test, and one that
#    makes it better updates README.
# Margins, in percentage points: the simulation is seeded and the whole run
# bit-deterministic (the same map, cell for cell, on every run: README, "Test
# scenes and accuracy"), so the margins only leave room for small legitimate
# changes (another compiler's rounding); they sit below the effects of the
# mutants README lists. CONFIG (optional) is passed to
# the replay: how a mis-set threshold is tried against these bars by hand.
set -euo pipefail
sim=$1 travd=$2 scene=$3 width=$4 height=$5 work=$6 readme=$7 row=$8
config=()
[[ $# -ge 9 ]] && config=(--config "$9")
margin_wrong=0.3 margin_unknown=0.5 margin_ft=0.05 margin_ft_obstacles=0.3
rm -rf "$work"
mkdir -p "$work"
"$sim" --scene "$scene" --width "$width" --height "$height" --out "$work/seq" >"$work/sim.log"
"$travd" replay "$work/seq" --out "$work/map" --quiet "${config[@]}"
line=$("$travd" score "$work/map/map.yaml" "$work/seq/groundtruth_map.yaml" --max-wrong-pct 5 \
  --max-false-traversable-pct 1 | tail -1)
echo "$line"

# | ROW | cells | wrong | unknown | false-traversable of all | of obstacles |
readme_row=$(grep -F "| $row |" "$readme" | head -1)
[[ -n $readme_row ]] || { echo "FAIL: no row '| $row |' in $readme"; exit 1; }
column() { awk -F'|' -v c="$1" '{ gsub(/[ %]/, "", $c); print $c }' <<<"$readme_row"; }
field() { sed -n "s/.* $1 \([0-9.]*\)%.*/\1/p" <<<"$line"; }
failures=0
guard() {  # name measured readme margin
  if [[ -z $2 || -z $3 ]]; then
    echo "FAIL $1: cannot read the figure (measured '$2', README '$3')"; failures=$((failures + 1)); return
  fi
  if awk -v v="$2" -v r="$3" -v m="$4" 'BEGIN { d = v - r; exit !(d > m + 1e-9 || -d > m + 1e-9) }'; then
    echo "FAIL $scene $1: $2 % against $3 % in README (margin +-$4 points)"; failures=$((failures + 1))
  else
    echo "ok   $scene $1: $2 % (README $3 %, margin +-$4)"
  fi
}
guard wrong "$(field wrong)" "$(column 4)" $margin_wrong
guard unknown "$(field unknown)" "$(column 5)" $margin_unknown
guard "false-traversable of all" "$(field "false traversable")" "$(column 6)" $margin_ft
guard "false-traversable of obstacles" "$(field "false traversable of obstacles")" "$(column 7)" \
  $margin_ft_obstacles
exit $((failures > 0))
