#!/usr/bin/env bash
# Regenerates every result table of docs/results/ (the README's results section) for one model:
# runs each `dsc eval` command into out/results/<name>, then copies tables.md, results.csv and
# the plots the README shows into docs/results/. About two hours on 2 cores; the real-scan check runs only where ../shared/data holds the real scans.
#
#   scripts/results.sh [MODEL] [BUILD]          (MODEL default models/dsc-default.dscm, BUILD build)
#   DRY=1 scripts/results.sh                    (print the commands, run nothing)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
model=${1:-$root/models/dsc-default.dscm}
build=${2:-$root/build}
dsc="$build/apps/dsc/dsc"
out="$root/out/results"
res="$root/docs/results"
threads=${THREADS:-2}
sims=00,02,05,06,07,08

run() {  # name, dsc eval options...
  local name=$1; shift
  echo "dsc eval $* --out out/results/$name" >&2
  [ -n "${DRY:-}" ] && return 0
  "$dsc" eval "$@" --threads "$threads" --out "$out/$name"
}
keep() {  # name, target prefix: tables.md and results.csv of out/results/<name>
  [ -n "${DRY:-}" ] && return 0
  cp "$out/$1/tables.md" "$res/$2-tables.md.tmp" && mv "$res/$2-tables.md.tmp" "$res/$2-tables.md"
  cp "$out/$1/results.csv" "$res/$2-results.csv.tmp" && mv "$res/$2-results.csv.tmp" "$res/$2-results.csv"
}

[ -n "${DRY:-}" ] || [ -x "$dsc" ] || { echo "no $dsc: build first (make build)" >&2; exit 2; }
[ -n "${DRY:-}" ] || mkdir -p "$out" "$res"

# 1. F1max / EP and robustness of DSC and the baselines, every 2nd frame (README tables 1 and 2)
run stride2 --sim "$sims" --methods dsc,sc,isc,m2dp,iris --model "$model" --stride 2 --rotate --occlude
keep stride2 sim-stride2
if [ -z "${DRY:-}" ]; then
  cp "$out"/stride2/plots/pr_none_*.png "$res"/
  for m in dsc sc; do cp "$out/stride2/plots/loops_none_${m}_08.png" "$res"/; done
fi
# the heading-bound model at 12 headings, for comparison
run heading --sim "$sims" --methods dsc,dsc-yaw2,dsc-yaw12 --model "$root/models/dsc-heading.dscm" \
    --stride 2 --rotate --occlude --no-plots
keep heading sim-stride2-heading

# 2. other LiDARs, every 4th frame, the same model (README table 3)
for sensor in vlp16 os1-64; do
  run "$sensor" --sim "$sims" --methods dsc,sc,iris --model "$model" --stride 4 --sensor "$sensor" --rotate --no-plots
  keep "$sensor" "sim-$sensor"
done

# 2b. worlds never used in training or selection (README table 3b)
for world in 50 51 52; do
  run "world$world" --sim "$sims" --methods dsc,sc,iris --model "$model" --stride 4 --sim-seed "$world" \
      --rotate --occlude --no-plots
  keep "world$world" "sim-world$world"
done

# 3. difficulty of the simulated world: Scan Context in one world without the KITTI profiles
run oneworld --sim "$sims" --methods sc --stride 2 --world-profile none --no-plots
keep oneworld sim-oneworld-sc

# 3b. Semantic Scan Context on the simulator's labels, every 8th frame (docs/baselines.md): with
# DSC and SC, then with noisy labels (both kinds, each kind alone)
run ssc-stride8 --sim "$sims" --methods dsc,sc,ssc --model "$model" --stride 8 --rotate --occlude \
    --label-noise 0.1 --label-confusion 0.2 --no-plots
keep ssc-stride8 sim-stride8-ssc
run ssc-stride8-confusion --sim "$sims" --methods ssc --stride 8 --skip-plain --label-confusion 0.2 --no-plots
keep ssc-stride8-confusion sim-stride8-ssc-confusion
run ssc-stride8-noise --sim "$sims" --methods ssc --stride 8 --skip-plain --label-noise 0.1 --no-plots
keep ssc-stride8-noise sim-stride8-ssc-noise

# 4. the 13 real scans (11 of KITTI 00, the real 08 reverse revisit 720/1500)
S="$root/../shared/data/kitti/sequences"
if [ -f "$S/08/velodyne/001500.bin" ] || [ -n "${DRY:-}" ]; then
  run real13 --input "$S/00" --input "$S/08" --allow-sparse --concat --pairs generated \
      --positive-distance 5 --min-index-gap 0 --time-rule positives \
      --methods dsc,sc,isc,m2dp,iris --model "$model" --rotate --occlude --no-plots
  keep real13 real-13
else
  echo "no real scans under $S: real-13 tables left as they are" >&2
fi
echo "docs/results/ updated; copy the tables into README.md's results section" >&2
