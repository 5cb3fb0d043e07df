#!/usr/bin/env bash
# Runs the libFuzzer targets of a build configured with -DSLVNAV_FUZZ=ON (tests/fuzz/CMakeLists.txt) over their seeds.
#
#   tests/fuzz/run.sh BUILD 0 [TARGET...]        every seed and fixture once, as plain inputs (the ctest entries
#                                                fuzz.<target>.seeds); fails on the first crash
#   tests/fuzz/run.sh BUILD SECONDS [TARGET...]  fuzz each target for SECONDS, SLVNAV_FUZZ_JOBS (2) at a time;
#                                                fails when any target finds a crash, a leak, a timeout or an OOM
#
# TARGET: fuzz_config_graph, fuzz_csv_table, fuzz_csv_readers, fuzz_image (default: all four). Seeds come from the
# repository at run time (configs and test fixtures, the EuRoC CSVs' first lines) beside tests/fuzz/corpus/<target>
# (seeds made for the target) and tests/fuzz/fixtures/<target> (every crash found, as its smallest input). A fuzzing
# run keeps what it learns in BUILD/fuzz/corpus/<target> (reused by the next run) and writes findings to
# BUILD/fuzz/artifacts/<target>/; extra libFuzzer flags can be given in SLVNAV_FUZZ_FLAGS.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
src=$(cd "$here/../.." && pwd)
build=$(cd "$1" && pwd)
seconds=$2
shift 2
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_config_graph fuzz_csv_table fuzz_csv_readers fuzz_image)

# The repository's seed files of a target, one per line.
seed_files() {
  case $1 in
    fuzz_config_graph) find "$src/config" "$src/examples" "$src/tests" -name '*.yaml' -not -path "$here/*" ;;
    fuzz_csv_table | fuzz_csv_readers) find "$src/tests/io/data" -type f ;;
    fuzz_image) ;;
    *) echo "run.sh: unknown target '$1'" >&2; exit 2 ;;
  esac
  for d in "$here/corpus/$1" "$here/fixtures/$1"; do
    [ -d "$d" ] && find "$d" -type f
  done
  return 0
}

# A folder of seeds for target $1 in $2: the repository's files, and the EuRoC logs' first 40 lines for the CSV
# readers (the whole files are 3.4 MB; a fuzzer mutates small inputs faster).
make_corpus() {
  mkdir -p "$2"
  local i=0 f
  while IFS= read -r f; do
    cp "$f" "$2/seed_$((i++))_$(basename "$f")"
  done < <(seed_files "$1")
  if [[ $1 == fuzz_csv_* ]]; then
    for f in "$src"/config/euroc/*/*.csv; do head -n 40 "$f" > "$2/euroc_head_$(basename "$f")"; done
  fi
}

dict_of() {
  case $1 in
    fuzz_config_graph) echo "-dict=$here/config_graph.dict" ;;
    fuzz_csv_*) echo "-dict=$here/csv.dict" ;;
  esac
}

run_one() {
  local target=$1 bin=$build/fuzz/$1
  [ -x "$bin" ] || { echo "run.sh: $bin is missing (configure with -DSLVNAV_FUZZ=ON and build it)" >&2; return 2; }
  local tmp
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' RETURN
  make_corpus "$target" "$tmp/seeds"
  if [ "$seconds" = 0 ]; then
    local n
    n=$(find "$tmp/seeds" -type f | wc -l)
    [ "$n" -gt 0 ] || { echo "run.sh: no seeds for $target" >&2; return 1; }
    # Plain inputs (not a corpus folder): each is run once, nothing is written; a crash ends with its report.
    "$bin" -artifact_prefix="$tmp/" "$tmp"/seeds/* > "$tmp/log" 2>&1 || { cat "$tmp/log"; return 1; }
    echo "$target: $n seeds and fixtures, no crash"
    return 0
  fi
  local corpus=$build/fuzz/corpus/$target artifacts=$build/fuzz/artifacts/$target log=$build/fuzz/logs/$target.log
  mkdir -p "$corpus" "$artifacts" "$(dirname "$log")"
  # -timeout: one input running for 10 s is a finding (a hang); -rss_limit_mb: libFuzzer's default memory limit,
  # written out; new inputs go to $corpus (the first folder), the seeds are read only.
  # shellcheck disable=SC2046,SC2086
  if "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 $(dict_of "$target") \
       -artifact_prefix="$artifacts/" ${SLVNAV_FUZZ_FLAGS:-} "$corpus" "$tmp/seeds" > "$log" 2>&1; then
    echo "$target: ${seconds} s, $(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$') inputs, no finding"
  else
    echo "$target: FINDING (log: $log)" >&2
    grep -E -A40 'ERROR: |==ERROR|runtime error|broken promise|deadly signal|Test unit written' "$log" | head -80 >&2
    echo "reproduce: $bin $artifacts/<crash file>   (the smallest input: add -minimize_crash=1 -runs=100000)" >&2
    return 1
  fi
}

if [ "$seconds" != 0 ] && [ ${#targets[@]} -gt 1 ]; then
  # Two at a time on the build machine's two cores; every target runs even when one fails.
  export -f run_one seed_files make_corpus dict_of
  export here src build seconds
  printf '%s\n' "${targets[@]}" | xargs -P "${SLVNAV_FUZZ_JOBS:-2}" -I{} bash -c 'run_one {}'
else
  status=0
  for t in "${targets[@]}"; do run_one "$t" || status=1; done
  exit $status
fi
