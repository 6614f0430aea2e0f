# Bad input that used to throw out of main (a folder where a file belongs):
# every program names the file and exits 2, and nothing aborts.
. "$(dirname "$0")/lib.sh" "$@"
mkdir -p "$TMP/dir" "$TMP/w/maps.yaml"
printf 'map: maps.yaml\nstart: {x: 0.5, y: 0.4, theta: 0}\nnest: {x: 0.5, y: 0.4}\n' \
  >"$TMP/w/folder_map.yaml"
# expect CODE NEEDLE PROGRAM ARGS...: the exit code and a line naming the problem.
expect() {
  local code=$1 needle=$2
  shift 2
  "$@" >"$TMP/out" 2>"$TMP/err"
  local rc=$?
  [ "$rc" = "$code" ] || { cat "$TMP/err"; fail "$*: exit $rc (expected $code)"; }
  grep -qF -- "$needle" "$TMP/err" || { cat "$TMP/err"; fail "$*: no '$needle'"; }
  ! grep -q "terminate called" "$TMP/err" || fail "$*: an exception escaped main"
}
expect 2 "$TMP/dir: is a directory" "$KHEPD" replay "$TMP/dir"
expect 2 "$TMP/dir: is a directory" "$KHEPD" log info "$TMP/dir"
expect 2 "$TMP/dir: is a directory" "$KHEPD" log export "$TMP/dir" --tum
expect 2 "$TMP/dir: is a directory" "$KHEPD" run --sim box --config "$TMP/dir" --out "$TMP/o1"
expect 2 "field 'map': cannot load the map $TMP/w/maps.yaml: is a directory" \
  "$KHEPD" run --sim "$TMP/w/folder_map.yaml" --out "$TMP/o2"
[ ! -e "$TMP/o2" ] || fail "khepd left $TMP/o2 behind for a bad world"
expect 2 "field 'map': cannot load the map $TMP/w/maps.yaml: is a directory" \
  "$SIM" --world "$TMP/w/folder_map.yaml"
expect 2 "$TMP/w/folder_map.yaml: field 'map'" "$SIM" --print-world --world "$TMP/w/folder_map.yaml"
expect 2 "$TMP/dir: is a directory" "$SIM" --print-map "$TMP/dir"
pass "folders given as files: named, exit 2, nothing thrown out of main"
