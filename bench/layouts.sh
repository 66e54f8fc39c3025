#!/usr/bin/env bash
# imucal calibrate over a matrix of export layouts (issue 17): five simulated
# six-position runs (60 s, 100 Hz) rewritten by bench/layouts.py in each layout;
# per layout, whole-process medians (hyperfine) of `imucal calibrate` on the five
# runs, of the seed's pandas pipeline (bench/seed_appendix_c.py) on the same 30
# files, and of `cat` of those files to /dev/null (the floor), same run.
# Targets: >= 30x the seed pipeline, within 3x of cat.
# Usage: bench/layouts.sh [BUILD_DIR]   (needs python3-pandas, python3-scipy, hyperfine)
set -euo pipefail
build=${1:-build}
here=$(cd "$(dirname "$0")" && pwd)
imucal="$build/cli/imucal"
python=/usr/bin/python3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

for r in 1 2 3 4 5; do
  "$imucal" simulate --out "$work/sim" --seed "$r" --seconds 60 --rate-hz 100 --names seed \
    --prefix "run${r}_" >/dev/null
done
rm "$work"/sim/*truth.json

median() { "$python" -c 'import json,sys; print(json.load(open(sys.argv[1]))["results"][0]["median"])' "$1"; }
printf "%-26s %8s %12s %11s %10s %9s %8s\n" layout "KB/file" "calibrate x5" "seed x5" "cat" "vs seed" "vs cat"
for layout in long-space-19 long-tab-19 short-tab-9 short-comma-9 long-semicolon-19 \
              mtw2-tab-19 mtw2-space-19 long-tab-25-crlf short-space-25; do
  dir="$work/$layout"
  "$python" "$here/layouts.py" "$layout" "$work/sim" "$dir"
  case $layout in
    long-*) skip=12 ;; short-*) skip=2 ;; mtw2-*) skip=5 ;;
  esac
  case $layout in
    *-tab-*) sep=$'\t' ;; *-space-*) sep=' ' ;; *-comma-*) sep=',' ;; *-semicolon-*) sep=';' ;;
  esac
  runs="for r in 1 2 3 4 5; do $imucal calibrate $dir/run\${r}_*.txt >/dev/null; done"
  hyperfine --style none --warmup 2 --runs 20 --export-json "$work/i.json" "$runs" >/dev/null 2>&1
  hyperfine --style none --warmup 2 --runs 20 --export-json "$work/c.json" "cat $dir/*.txt >/dev/null" >/dev/null 2>&1
  IMUCAL_SEED_SEP=$sep IMUCAL_SEED_SKIPROWS=$skip hyperfine --style none --warmup 1 --runs 3 \
    --export-json "$work/p.json" "$python $here/seed_appendix_c.py $dir" >/dev/null 2>&1
  kb=$(( $(du -b "$dir"/run1_*.txt | awk '{s += $1} END {print s}') / 6 / 1024 ))
  awk -v l="$layout" -v kb="$kb" -v i="$(median "$work/i.json")" -v p="$(median "$work/p.json")" \
      -v c="$(median "$work/c.json")" 'BEGIN {
    printf "%-26s %8d %9.1f ms %8.0f ms %7.1f ms %8.1fx %7.1fx\n", l, kb, i * 1000, p * 1000, c * 1000, p / i, i / c }'
done
