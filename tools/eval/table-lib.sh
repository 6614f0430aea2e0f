# tools/eval/table-lib.sh: what the table commands (mission-table,
# realtime-table, arena-table) share; sourced by them, not run. Each table
# is khep-eval run once per configuration into OUT/WORLD/NAME, then
# `khep-eval compare` over those folders into OUT/table.md.
#
#   KHEP_EVAL=build/host/tools/eval/khep-eval (the launcher CMake writes; default
#                                         in $KHEP_BUILD_DIR/host as tools/demo builds)
#   FIRST_SEED=1 SEEDS=10                 seeds FIRST_SEED .. FIRST_SEED+SEEDS-1 (the
#                                         report seeds 1-10; tune on 101-110)

# table_setup NAME DEFAULT_OUT [OUT]: resolve OUT (against the caller's
# folder) into $out, go to the source tree, find khep-eval ($eval_bin, exit 2
# naming NAME when it is missing), read the seeds ($first_seed, $seeds).
table_setup() {
  local name=$1 default_out=$2 arg=${3:-}
  [ -z "${KHEP_BUILD_DIR:-}" ] || KHEP_BUILD_DIR="$(realpath -m -- "$KHEP_BUILD_DIR")"
  [ -z "${KHEP_EVAL:-}" ] || KHEP_EVAL="$(realpath -m -- "$KHEP_EVAL")"
  out=$(realpath -m -- "${arg:-$default_out}")
  cd "$(dirname "${BASH_SOURCE[0]}")/../.." || exit 1
  eval_bin=${KHEP_EVAL:-${KHEP_BUILD_DIR:-build}/host/tools/eval/khep-eval}
  [ -x "$eval_bin" ] || { echo "$name: $eval_bin not found; build it (cmake --build build/host --target khep-eval) or set KHEP_EVAL" >&2; exit 2; }
  first_seed=${FIRST_SEED:-1}
  seeds=${SEEDS:-10}
  mkdir -p "$out"
  dirs=()
}

# table_worlds LIST: the words of LIST into the array $worlds, or, when LIST
# is empty, every world in tools/sim/worlds.
table_worlds() {
  worlds=()
  if [ -n "${1:-}" ]; then
    read -r -a worlds <<<"$1"
  else
    local f
    for f in tools/sim/worlds/*.yaml; do worlds+=("$(basename "$f" .yaml)"); done
  fi
}

# table_run WORLD NAME ARGS...: one khep-eval configuration into
# OUT/WORLD/NAME ($duration, $jobs set by the caller).
table_run() {
  local world=$1 name=$2; shift 2
  echo "=== $world: $name"
  # Exit 1 (a seed failed) still leaves a report to compare.
  "$eval_bin" --world "$world" --first-seed "$first_seed" --seeds "$seeds" \
    --duration "$duration" --jobs "$jobs" --reuse --out "$out/$world/$name" "$@" || [ $? -eq 1 ]
  dirs+=("$out/$world/$name")
}

# table_compare [ARGS...]: khep-eval compare over every folder run since
# dirs was last emptied, into OUT/$TABLE_FILE (default table.md; ARGS:
# compare's own, e.g. --table arena).
table_compare() {
  local file=${TABLE_FILE:-table.md}
  echo "=== compare"
  "$eval_bin" compare "${dirs[@]}" --out "$out/$file" "$@"
  echo "table in $out/$file"
}
