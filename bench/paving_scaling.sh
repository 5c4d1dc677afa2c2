#!/usr/bin/env bash
# Paving throughput (boxes examined per second of certify()'s paving) on 1
# and 2 MPI ranks and 1 and 2 threads per rank (issue 20), from
# certificate.json's stats.boxes_examined and wall_seconds (the paving
# alone), and the whole command's wall time. Checks that every
# configuration writes the same certificate.json as the first (apart from
# wall_seconds).
#   bench/paving_scaling.sh [CASE] [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
case_file="${1:-$root/cases/certify/paper_inertia20.yaml}"
qcd="${2:-$root/build}/app/qcd"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
mpirun=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && mpirun+=(--allow-run-as-root)
printf "%-18s %8s %10s %10s %9s %10s\n" configuration boxes "paving s" "boxes/s" speedup "command s"
base=""
for cfg in "1 1" "1 2" "2 1" "2 2"; do
  set -- $cfg
  ranks=$1 threads=$2
  dir="$out/r${ranks}t${threads}"
  # One path for every configuration (certificate.json names its case file).
  sed "s/^  threads: .*/  threads: $threads/" "$case_file" > "$out/case.yaml"
  grep -q "^  threads: $threads" "$out/case.yaml" || { echo "$case_file: no 'threads:' line in its certify section"; exit 1; }
  start=$(date +%s.%N)
  if [ "$ranks" = 1 ]; then
    "$qcd" certify "$out/case.yaml" --out "$dir" >/dev/null 2>&1
  else
    "${mpirun[@]}" -np "$ranks" "$qcd" certify "$out/case.yaml" --out "$dir" >/dev/null 2>&1
  fi
  t=$(echo "$(date +%s.%N) - $start" | bc -l)
  read -r boxes paving < <(python3 -c 'import json,sys; j=json.load(open(sys.argv[1])); print(j["stats"]["boxes_examined"], j["wall_seconds"])' "$dir/certificate.json")
  rate=$(echo "$boxes / $paving" | bc -l)
  [ -z "$base" ] && base=$rate
  if ! cmp -s <(grep -v wall_seconds "$out/r1t1/certificate.json") <(grep -v wall_seconds "$dir/certificate.json"); then
    echo "certificate.json differs for $ranks ranks x $threads threads"
    exit 1
  fi
  printf "%-18s %8d %10.2f %10.0f %9.2f %10.1f\n" "$ranks rank x $threads thr" "$boxes" "$paving" "$rate" "$(echo "$rate / $base" | bc -l)" "$t"
done
