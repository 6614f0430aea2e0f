# Shared by the integration tests: khepd and khep-sim as real processes on
# real pseudo-terminals, no mocks. Usage: . lib.sh KHEPD KHEP_SIM
set -uo pipefail
# Not the caller's terminal: khepd reads keys from a terminal on stdin
# (food_key.sh gives it a pseudo-terminal of its own).
exec </dev/null
KHEPD=$1
SIM=$2
WORLD_NAME=iar2016
TMP=$(mktemp -d /tmp/khep-it-XXXXXX)
PIDS=()
cleanup() {
  local p
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  wait 2>/dev/null
  if [ "${KEEP:-0}" = 1 ]; then echo "kept $TMP"; else rm -rf "$TMP"; fi
}
trap cleanup EXIT

fail() { echo "FAIL: $*" >&2; exit 1; }
pass() { echo "PASS: $*"; }
now_ms() { echo $(( $(date +%s%N) / 1000000 )); }

# wait_for SECONDS COMMAND...: retry COMMAND every 20 ms until it succeeds.
wait_for() {
  local limit=$(( $(now_ms) + $1 * 1000 )); shift
  until "$@"; do
    [ "$(now_ms)" -lt "$limit" ] || return 1
    sleep 0.02
  done
}

# start_sim LINK OUT [ARGS...]: khep-sim in the background (pid in SIM_PID).
start_sim() {
  local link=$1 out=$2; shift 2
  "$SIM" --world "$WORLD_FILE" --link "$link" --out "$out" "$@" >>"$out.log" 2>&1 &
  SIM_PID=$!
  PIDS+=("$SIM_PID")
  wait_for 10 test -e "$link" || fail "khep-sim did not make $link"
}

# field FILE KEY: the value after "KEY: " in a key: value file.
field() { sed -n "s/^ *$2: //p" "$1" | head -1 | cut -d' ' -f1; }

WORLD_FILE=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)/tools/sim/worlds/$WORLD_NAME.yaml
[ -f "$WORLD_FILE" ] || fail "no world $WORLD_FILE"
[ -x "$KHEPD" ] || fail "no khepd at $KHEPD"
[ -x "$SIM" ] || fail "no khep-sim at $SIM"
