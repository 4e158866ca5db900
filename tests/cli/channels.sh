#!/bin/sh
# neckmon channels / convert on real files: output, JSON, exit codes, error messages
. "$(dirname "$0")/lib/common.sh" || exit 1

expect_rc 0 "$bin" channels dummy_inputs/isomme_sample/Channel/test.001
grep -q '24NECKUP00P2MOZP' "$tmp/out" || fail "no code in: $(cat "$tmp/out")"
grep -q '2.1718 (0.1417)' "$tmp/out" || fail "max/time not shown: $(cat "$tmp/out")"
grep -q 'dummy: P2' "$tmp/out" || fail "dummy not detected"

"$bin" channels dummy_inputs/csv/NBDL_12g_1607.csv --json > "$tmp/c.json" || fail "json exit"
grep -q '"role":	"head.ry"' "$tmp/c.json" || fail "role head.ry missing in JSON"
grep -q '"rate_Hz":	2000' "$tmp/c.json" || fail "rate 2000 Hz missing in JSON"

"$bin" --version | grep -q '^neckmon [0-9]' || fail "--version"
"$bin" channels --help | grep -q 'usage: neckmon channels' || fail "--help"

expect_rc 2 "$bin" channels                 # no INPUT
expect_rc 2 "$bin" channels --bogus x       # a bad option
expect_rc 2 "$bin" nosuchcommand

printf 'time_ms,t1.ax [g]\n0,1\n0.5,zz\n' > "$tmp/bad.csv"
expect_rc 3 "$bin" channels "$tmp/bad.csv"
cat "$tmp/out" "$tmp/err" | grep -q "bad.csv:3: " ||
    fail "error does not name file and line: $(cat "$tmp/out" "$tmp/err")"

# convert to every format and back: same minimum and maximum
for ext in csv h5 mat; do
    "$bin" convert dummy_inputs/csv/NBDL_12g_1607.csv "$tmp/x.$ext" >/dev/null || fail "convert to $ext"
    "$bin" channels "$tmp/x.$ext" | grep '11HEAD0000VMANY0' > "$tmp/line.$ext" || fail "read back $ext"
done
"$bin" convert dummy_inputs/csv/NBDL_12g_1607.csv "$tmp/iso_test" >/dev/null || fail "convert to ISO-MME"
[ -f "$tmp/iso_test/iso_test.mme" ] && [ -f "$tmp/iso_test/Channel/iso_test.chn" ] || fail "ISO-MME layout"
"$bin" channels "$tmp/iso_test" | grep '11HEAD0000VMANY0' > "$tmp/line.iso" || fail "read back ISO-MME"
for ext in h5 mat iso; do
    cmp -s "$tmp/line.csv" "$tmp/line.$ext" || fail "$ext differs: $(cat "$tmp/line.$ext")"
done
ls "$tmp"/*.tmp.* >/dev/null 2>&1 && fail "temporary files left behind"
finish
