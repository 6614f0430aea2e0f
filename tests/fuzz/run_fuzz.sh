#!/bin/sh
# ctest fuzz_<name> and fuzz_<name>_long: replay the saved regression inputs
# of one libFuzzer target, then fuzz it, seeded from <seed dir>, with new
# inputs kept in <work corpus dir>, for a fixed number of executions
# ("runs N": CI) or for $KHEP_FUZZ_SECONDS seconds ("seconds", default 300;
# read when the test runs), and print the execution count.
#   run_fuzz.sh <name> <binary> <seed dir> <work corpus dir> <regression dir> <dict|-> runs N|seconds
# <dict> is a libFuzzer dictionary (tokens of the format), or - for none.
# Regression inputs are the files named <name>-* under <regression dir>
# (tests/regression/issue_<n>_<slug>/<name>-<what>). A crash, leak, hang
# (10 s), allocation over 512 MB or sanitizer report is written to
# <regression dir>/<name>-crash-<sha1> (leak-, timeout-, oom-): minimise it
# (<binary> -minimize_crash=1 -runs=10000 FILE), move it to an issue folder,
# fix the reader, and it is replayed here from then on.
set -u
name=$1 bin=$2 seeds=$3 corpus=$4 regress=$5 dict=$6 mode=$7
case $mode in
  runs) limit="-runs=$8" what="$8 executions" ;;
  seconds) secs=${KHEP_FUZZ_SECONDS:-300}; limit="-max_total_time=$secs" what="$secs s" ;;
  *) echo "run_fuzz.sh: mode '$mode' is neither 'runs N' nor 'seconds'" >&2; exit 2 ;;
esac
log=$corpus.log
mkdir -p "$corpus" "$regress"
if [ ! -x "$bin" ]; then
  echo "$name: $bin not built (build the host preset with clang installed)"; exit 1
fi
if [ ! -d "$seeds" ]; then
  echo "$name: no seeds in $seeds (the test fuzz_seeds makes them)"; exit 1
fi
limits="-timeout=10 -rss_limit_mb=1024 -malloc_limit_mb=512"
[ "$dict" = - ] || limit="$limit -dict=$dict"

saved=$(find "$regress" -type f -name "$name-*" 2>/dev/null | sort)
if [ -n "$saved" ]; then
  # shellcheck disable=SC2086
  if ! "$bin" $limits $saved >"$log" 2>&1; then
    tail -60 "$log"; echo "$name: a saved regression input fails (list: $(echo $saved))"; exit 1
  fi
  echo "$name: $(echo "$saved" | wc -l) regression inputs replayed"
fi

# shellcheck disable=SC2086
"$bin" $limit $limits -print_final_stats=1 -artifact_prefix="$regress/$name-" \
  "$corpus" "$seeds" >"$log" 2>&1
rc=$?
runs=$(sed -n 's/^Done \([0-9][0-9]*\) runs.*/\1/p' "$log" | tail -1)
if [ $rc -ne 0 ] || [ -z "$runs" ]; then
  tail -60 "$log"; echo "$name: FAILED (exit $rc); the input is in $regress"; exit 1
fi
echo "$name: $runs executions ($what), no crash (corpus $(ls "$corpus" | wc -l) inputs, log $log)"
