#!/usr/bin/env bash
# Monte Carlo campaign wall time on 1 and 2 MPI ranks and 1 and 2 threads
# (issue 20): trajectory 1 (cases/falsify/paper_pfoid.yaml, its
# falsification space), RUNS runs, no plots. Checks that every
# configuration writes the same runs.csv as the first.
#   bench/mpi_scaling.sh [RUNS] [BUILD_DIR]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
runs="${1:-1000}"
qcd="${2:-$root/build}/app/qcd"
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
mpirun=(mpirun --oversubscribe)
[ "$(id -u)" = 0 ] && mpirun+=(--allow-run-as-root)
printf "%-18s %10s %12s %9s\n" configuration seconds "runs/s" speedup
base=""
for cfg in "1 1" "1 2" "2 1" "2 2"; do
  set -- $cfg
  ranks=$1 threads=$2
  dir="$out/r${ranks}t${threads}"
  start=$(date +%s.%N)
  if [ "$ranks" = 1 ]; then
    "$qcd" montecarlo "$root/cases/falsify/paper_pfoid.yaml" --runs "$runs" --threads "$threads" --no-plots --out "$dir" >/dev/null 2>&1
  else
    "${mpirun[@]}" -np "$ranks" "$qcd" montecarlo "$root/cases/falsify/paper_pfoid.yaml" --runs "$runs" --threads "$threads" --no-plots --out "$dir" >/dev/null 2>&1
  fi
  t=$(echo "$(date +%s.%N) - $start" | bc -l)
  [ -z "$base" ] && base=$t
  cmp -s "$out/r1t1/runs.csv" "$dir/runs.csv" || { echo "runs.csv differs for $ranks ranks x $threads threads"; exit 1; }
  printf "%-18s %10.1f %12.2f %9.2f\n" "$ranks rank x $threads thr" "$t" "$(echo "$runs / $t" | bc -l)" "$(echo "$base / $t" | bc -l)"
done
