# Damaged logs, made from a real recorded one: cuts at several offsets, bit
# flips, a bad length (last and mid-file), a crafted record, two logs
# concatenated (and a flip in the second). Every reader (replay, log info,
# log export --tum / --csv) prints the same damage report on stderr (what,
# at which byte, records and bytes skipped) and exits 1; --allow-damage
# exits 0 with the same report; outputs hold the whole records.
. "$(dirname "$0")/lib.sh" "$@"
tool="python3 $(dirname "$0")/klog_tool.py"
"$KHEPD" run --sim box --fast --duration 3s --out "$TMP/run" --status off \
  >"$TMP/stdout" 2>&1 || { cat "$TMP/stdout"; fail "khepd run"; }
log=$TMP/run/khepd.klog
size=$(stat -c %s "$log")
n=$($tool records "$log" | wc -l)
[ "$n" -gt 100 ] || fail "only $n records"
rec() { $tool records "$log" | awk -v i="$1" '$1 == i { print $2, $3 }'; }
read -r last_off last_size <<<"$(rec $((n - 1)))"
read -r mid_off mid_size <<<"$(rec 100)"
read -r tel_off _ <<<"$($tool records "$log" | awk '$4 == 1 && $6 == 16 && ++k == 50 { print $2 }')"
clean_tum=$("$KHEPD" log export "$log" --tum | wc -l)

# name | expected report text (a grep -F pattern) | how to make it
cases=(
  "cut_last|torn tail at byte $last_off: a record cut short by the end of the file: 1 record, $((last_size - 7)) bytes skipped|cut $log @ $((size - 7))"
  "cut_header|torn tail at byte $last_off: a record cut short by the end of the file: 1 record, 3 bytes skipped|cut $log @ $((last_off + 3))"
  "cut_mid|torn tail at byte $mid_off: a record cut short by the end of the file: 1 record, 10 bytes skipped|cut $log @ $((mid_off + 10))"
  "flip_mid|damaged at byte $mid_off: a record whose CRC fails: 1 record, $mid_size bytes skipped|flip $log @ $((mid_off + 9)) 2"
  "flip_telemetry|damaged at byte $tel_off: a record whose CRC fails: 1 record|flip $log @ $((tel_off + 20)) 7"
  "len_last|torn tail at byte $last_off: a record cut short by the end of the file: 1 record, $last_size bytes skipped|setlen $log @ $((n - 1)) 9000"
  "len_mid|damaged at byte $mid_off: a record whose CRC fails: at least 1 record|setlen $log @ 100 20"
  "crafted|damaged at byte $mid_off: a whole record whose frame does not decode (khepd logs none such): 1 record, 32 bytes skipped|craft $log @ 100"
  "concat|damaged at byte $size: a second .klog header (logs concatenated: what follows is another run's): 32 bytes skipped|cat @ $log $log"
)
checked=0
for c in "${cases[@]}"; do
  IFS='|' read -r name want how <<<"$c"
  read -r op args <<<"$how"
  bad=$TMP/$name.klog
  case $op in
    cat) $tool cat "$bad" $log $log ;;
    *) $tool $op ${args/@/$bad} ;;
  esac
  i=0
  for reader in "replay" "log info" "log export --tum" "log export --csv"; do
    # shellcheck disable=SC2086
    "$KHEPD" $reader "$bad" >"$TMP/$name.$i.out" 2>"$TMP/$name.$i.err"
    rc=$?
    [ "$rc" = 1 ] || fail "$name: khepd $reader: exit $rc (expected 1)"
    grep -qF -- "khepd: $bad: $want" "$TMP/$name.$i.err" ||
      { cat "$TMP/$name.$i.err"; fail "$name: khepd $reader: no '$want'"; }
    grep -q "^khepd: $bad: damage: .* skipped" "$TMP/$name.$i.err" ||
      fail "$name: khepd $reader: no totals line"
    if [ "$i" -gt 0 ]; then
      cmp -s "$TMP/$name.0.err" "$TMP/$name.$i.err" ||
        { diff "$TMP/$name.0.err" "$TMP/$name.$i.err"; fail "$name: khepd $reader reports differently"; }
    fi
    # --allow-damage: each reader in turn, one per case (time).
    if [ $(((checked / 4 + i) % 4)) = 0 ]; then
      # shellcheck disable=SC2086
      "$KHEPD" $reader "$bad" --allow-damage >/dev/null 2>"$TMP/$name.allow.err" ||
        fail "$name: khepd $reader --allow-damage: exit $?"
      grep -qF -- "$want" "$TMP/$name.allow.err" || fail "$name: --allow-damage hid the report"
    fi
    i=$((i + 1))
    checked=$((checked + 1))
  done
  # The export holds every whole record's pose: at most one telemetry lost.
  got=$(wc -l <"$TMP/$name.2.out")
  case $name in
    concat) [ "$got" = $((2 * clean_tum)) ] || fail "$name: $got TUM lines of $((2 * clean_tum))" ;;
    cut_mid) [ "$got" -gt 0 ] && [ "$got" -lt "$clean_tum" ] || fail "$name: $got TUM lines" ;;
    *) [ "$got" -ge $((clean_tum - 1)) ] || fail "$name: $got TUM lines of $clean_tum" ;;
  esac
done
# A clean log: no report, exit 0.
for reader in "replay" "log info" "log export --tum"; do
  # shellcheck disable=SC2086
  "$KHEPD" $reader "$log" >/dev/null 2>"$TMP/clean.err" || fail "clean: khepd $reader: exit $?"
  [ ! -s "$TMP/clean.err" ] || { cat "$TMP/clean.err"; fail "clean: khepd $reader printed"; }
done
pass "${#cases[@]} damaged logs x 4 readers ($checked runs): the same report, exit 1, 0 with --allow-damage"
