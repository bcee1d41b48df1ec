#!/usr/bin/env bash
# man_page.sh PROGRAM SECTION OUT.gz: the manual page of one installed
# program, made by help2man from the program's own --help and --version (the
# one source of what its options are), gzip -9n (reproducible, as lintian
# wants). The NAME line is the first line of --help after "PROGRAM: ". A
# program with subcommands (CLI11's "Subcommands:" block) gets a SUBCOMMANDS
# section holding each subcommand's --help.
set -euo pipefail
program=${1:?usage: man_page.sh PROGRAM SECTION OUT.gz}
section=${2:?usage: man_page.sh PROGRAM SECTION OUT.gz}
out=${3:?usage: man_page.sh PROGRAM SECTION OUT.gz}
name=$(basename "$program")
# Run by name from its directory, so the usage lines say "travd", not a build path.
export PATH="$(cd "$(dirname "$program")" && pwd):$PATH"
help=$("$name" --help)
description=$(head -n 1 <<<"$help" | sed "s/^$name: //")
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

# roff: a leading '.' or "'" starts a request and '\' escapes; keep them text.
roff_text() { sed -e 's/\\/\\e/g' -e "s/^\([.']\)/\\\\\&\1/"; }

mapfile -t subcommands < <(awk '/^Subcommands:/ {on = 1; next} on && /^  [a-z]/ {print $1} on && /^$/ {on = 0}' <<<"$help")
include=()
if ((${#subcommands[@]} > 0)); then
  {
    echo "[SUBCOMMANDS]"
    for sub in "${subcommands[@]}"; do
      echo ".SS $sub"
      echo ".nf"
      "$name" "$sub" --help | roff_text
      echo ".fi"
    done
  } >"$work/subcommands.h2m"
  include=(--include "$work/subcommands.h2m")
fi
help2man --no-info --section "$section" --name "$description" "${include[@]}" --output "$work/page" "$name"
gzip -9n -c "$work/page" >"$out"
