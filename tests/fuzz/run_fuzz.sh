#!/bin/sh
# ctest fuzz_parser: replay the saved crash inputs, then fuzz for
# $KHEP_FUZZ_SECONDS seconds (default 30; read when the test runs), seeded
# from the packet fixtures, and print the execution count.
#   run_fuzz.sh <fuzz_parser binary> <seed dir> <work corpus dir> <regression dir>
# A crash input is written to <regression dir>/fuzz_parser-crash-<sha1>;
# move it to tests/regression/issue_<n>_<slug>/ and it is replayed here.
set -u
bin=$1 seeds=$2 corpus=$3 regress=$4
secs=${KHEP_FUZZ_SECONDS:-30}
log=$corpus.log
mkdir -p "$corpus" "$regress"

saved=$(find "$regress" -type f -path '*fuzz_parser*' 2>/dev/null | sort)
if [ -n "$saved" ]; then
  # shellcheck disable=SC2086
  if ! "$bin" $saved >"$log" 2>&1; then
    cat "$log"; echo "fuzz_parser: a saved regression input fails"; exit 1
  fi
  echo "fuzz_parser: $(echo "$saved" | wc -l) regression inputs replayed"
fi

"$bin" -max_total_time="$secs" -timeout=10 -print_final_stats=1 \
  -artifact_prefix="$regress/fuzz_parser-" "$corpus" "$seeds" >"$log" 2>&1
rc=$?
runs=$(sed -n 's/^Done \([0-9][0-9]*\) runs.*/\1/p' "$log" | tail -1)
if [ $rc -ne 0 ] || [ -z "$runs" ]; then
  tail -40 "$log"; echo "fuzz_parser: FAILED (exit $rc); input in $regress"; exit 1
fi
echo "fuzz_parser: $runs executions in $secs s, no crash (corpus $(ls "$corpus" | wc -l) inputs)"
