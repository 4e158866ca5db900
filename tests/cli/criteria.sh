#!/bin/sh
# CLI tests of `neckmon criteria`: real files in, numbers and messages out.
# Run by `make test` with NM_BIN set to the built binary; exits nonzero when a check fails.
#
# Inputs: dummy_inputs/ (the NBDL volunteer tests in every format) and tables built here from
# ../shared/reference/data/generated/ (the Nij hand-check and the NIC half-sine).
. "$(dirname "$0")/lib/common.sh" || exit 1
shared=${NM_SHARED:-../shared}
gen="$shared/reference/data/generated"

# flatten cJSON's pretty print to path=value lines (nij.modes.NTF.max=0.25)
flat() {
    awk '
    function path(k,   p, i) { p = ""; for (i = 1; i <= d; i++) p = p st[i] "."; return p k }
    {
        line = $0; gsub(/^[ \t]+|,?[ \t]*$/, "", line)
        if (line ~ /^[}\]]$/) { d--; next }
        if (line == "}]") { d -= 2; next }
        if (line == "}, {" || line == "{") { if (line == "{") { d++; st[d] = "#" }; next }
        if (match(line, /^"[^"]*":[ \t]*/)) {
            key = substr(line, 2, index(substr(line, 2), "\"") - 1)
            val = substr(line, RLENGTH + 1)
            if (val == "{" || val == "[") { d++; st[d] = key; next }
            if (val == "[{") { d++; st[d] = key; d++; st[d] = "#"; next }
            gsub(/^"|"$/, "", val)
            print path(key) "=" val
        }
    }' | sed 's/^#\.//'
}

# the value at a path in a flattened file
get() {
    sed -n "s|^$2=||p" "$1" | head -n 1
}

# numbers: near A B TOL
near() {
    awk -v a="$1" -v b="$2" -v t="$3" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(a != "" && d <= t) }'
}

# ---------------------------------------------------------------- the Nij hand-check vector

awk -F, 'NR == 1 { print "time_s,neckup.fx [N],neckup.fz [N],neckup.my [N*m]"; next }
         { print $1 "," $2 "," $3 "," $4 }' "$gen/nij_handcheck_HIII50M.csv" >"$tmp/hand.csv"
expect_rc 0 "$bin" criteria "$tmp/hand.csv" --no-filter --dummy H3 --json
flat <"$tmp/out" >"$tmp/hand.flat"
near "$(get "$tmp/hand.flat" nij.max)" 1.0 1e-9 || fail "hand-check: nij.max $(get "$tmp/hand.flat" nij.max), expected 1"
[ "$(get "$tmp/hand.flat" nij.mode)" = NTF ] || fail "hand-check: nij.mode $(get "$tmp/hand.flat" nij.mode), expected NTF (first of the four 1.0 rows)"
near "$(get "$tmp/hand.flat" nij.time_s)" 0.001 1e-9 || fail "hand-check: nij.time_s"
for m in NTE:0.002 NTF:0.001 NCF:0.003 NCE:0.004; do
    near "$(get "$tmp/hand.flat" "nij.modes.${m%%:*}.max")" 1.0 1e-9 || fail "hand-check: ${m%%:*} max"
    near "$(get "$tmp/hand.flat" "nij.modes.${m%%:*}.time_s")" "${m#*:}" 1e-9 || fail "hand-check: ${m%%:*} time"
done
near "$(get "$tmp/hand.flat" neck_tension_max_N)" 4170 1e-9 || fail "hand-check: tension"
[ "$(get "$tmp/hand.flat" neck_tension_status)" = pass ] || fail "hand-check: 4170 N is at the FMVSS 208 limit: pass"
near "$(get "$tmp/hand.flat" neck_compression_max_N)" 3080 1e-9 || fail "hand-check: compression"
near "$(get "$tmp/hand.flat" risk.nij_ais3plus)" 0.2213 5e-5 || fail "hand-check: AIS3+ at Nij 1 is 0.2213, got $(get "$tmp/hand.flat" risk.nij_ais3plus)"
# the table shows the same
expect_rc 0 "$bin" criteria "$tmp/hand.csv" --no-filter --dummy H3
grep -q '^Nij (max, NTF tension-flexion) *1\.0000' "$tmp/out" || fail "hand-check table: Nij row"

# the condyle correction row alone (Fx turns a flexion load-cell moment into extension)
printf 'time_s,neckup.fx [N],neckup.fz [N],neckup.my [N*m]\n0,0,0,0\n0.001,3000,500,20\n0.002,0,0,0\n' >"$tmp/oc.csv"
expect_rc 0 "$bin" criteria "$tmp/oc.csv" --no-filter --dummy H3_50M --json
flat <"$tmp/out" >"$tmp/oc.flat"
[ "$(get "$tmp/oc.flat" nij.mode)" = NTE ] || fail "condyle correction: mode $(get "$tmp/oc.flat" nij.mode), expected NTE"
near "$(get "$tmp/oc.flat" nij.max)" 0.320427553 1e-9 || fail "condyle correction: nij.max"

# pre-trigger time base: the hand-check shifted by -10 ms
awk -F, 'NR == 1 { print; next } { printf "%.4f,%s,%s,%s\n", $1 - 0.010, $2, $3, $4 }' "$tmp/hand.csv" >"$tmp/pre.csv"
expect_rc 0 "$bin" criteria "$tmp/pre.csv" --no-filter --dummy H3 --json
flat <"$tmp/out" >"$tmp/pre.flat"
near "$(get "$tmp/pre.flat" nij.time_s)" -0.009 1e-9 || fail "pre-trigger: nij.time_s $(get "$tmp/pre.flat" nij.time_s), expected -0.009"
near "$(get "$tmp/pre.flat" nij.modes.NCE.time_s)" -0.006 1e-9 || fail "pre-trigger: NCE time"

# ---------------------------------------------------------------- NIC on the half-sine

awk -F, 'NR == 1 { print "time_s,t1.ax [m/s^2],head.ax [m/s^2]"; next } { print $1 "," $2 "," $3 }' \
    "$gen/nic_halfsine_T1_10kHz.csv" >"$tmp/nic.csv"
expect_rc 0 "$bin" criteria "$tmp/nic.csv" --no-filter --json
flat <"$tmp/out" >"$tmp/nic.flat"
near "$(get "$tmp/nic.flat" nic.max)" 45.3135 5e-5 || fail "NIC half-sine: $(get "$tmp/nic.flat" nic.max), expected 45.3135"
near "$(get "$tmp/nic.flat" nic.time_s)" 0.0847 1e-9 || fail "NIC half-sine: time"
# no neck channels: Nij not computed, said so, and null in the JSON (never 0)
[ "$(get "$tmp/nic.flat" nij.max)" = null ] || fail "NIC-only input: nij.max must be null, got $(get "$tmp/nic.flat" nij.max)"
case "$(get "$tmp/nic.flat" nij.status)" in
    "not computed: missing neckup.fx, neckup.fz, neckup.my"*) ;;
    *) fail "NIC-only input: nij.status '$(get "$tmp/nic.flat" nij.status)'" ;;
esac
[ "$(get "$tmp/nic.flat" risk.nij_ais3plus)" = null ] || fail "NIC-only input: risk must be null"
# a window up to 50 ms (head-restraint contact)
expect_rc 0 "$bin" criteria "$tmp/nic.csv" --no-filter --json --nic-window 0,50
flat <"$tmp/out" >"$tmp/nic50.flat"
near "$(get "$tmp/nic50.flat" nic.max)" 30.1321 2e-3 || fail "NIC to 50 ms: $(get "$tmp/nic50.flat" nic.max), expected 30.132"

# ---------------------------------------------------------------- a missing channel

awk -F, 'NR == 1 { print "time_s,neckup.fz [N],neckup.my [N*m]"; next } { print $1 "," $3 "," $4 }' \
    "$gen/nij_handcheck_HIII50M.csv" >"$tmp/nofx.csv"
expect_rc 0 "$bin" criteria "$tmp/nofx.csv" --no-filter --dummy H3
grep -q 'Nij (max) .*not computed: missing neckup.fx' "$tmp/out" || fail "missing Fx: the Nij row must say 'not computed: missing neckup.fx'"
grep -q '^upper-neck tension (CFC 600) *4170 ' "$tmp/out" || fail "missing Fx: tension is still computed from Fz"

# ---------------------------------------------------------------- the NBDL volunteer tests

for t in NBDL_12g_1607 NBDL_8g_1587; do
    expect_rc 0 "$bin" criteria "dummy_inputs/csv/$t.csv" --json
    flat <"$tmp/out" >"$tmp/$t.flat"
    [ "$(get "$tmp/$t.flat" loads.source)" = "inverse dynamics of the head" ] || fail "$t: loads from the head"
    case "$(get "$tmp/$t.flat" loads.basis)" in
        *"taken as world (sled) frame"*"head weight added"*) ;;
        *) fail "$t: the NBDL accelerations are sled-frame and kinematic: $(get "$tmp/$t.flat" loads.basis)" ;;
    esac
    nij=$(get "$tmp/$t.flat" nij.max)
    awk -v x="$nij" 'BEGIN { exit !(x > 0.05 && x < 1.0) }' || fail "$t: nij.max $nij out of range"
    [ "$(get "$tmp/$t.flat" nij.mode)" = NTF ] || fail "$t: a frontal volunteer test peaks in tension-flexion"
    awk -v x="$(get "$tmp/$t.flat" neck_tension_max_N)" 'BEGIN { exit !(x > 100 && x < 2000) }' || fail "$t: tension"
    awk -v x="$(get "$tmp/$t.flat" risk.nij_ais3plus)" 'BEGIN { exit !(x > 0 && x < 0.2213) }' || fail "$t: AIS3+"
    [ -n "$(get "$tmp/$t.flat" nij.modes.NCE.max)" ] || fail "$t: nij.modes.NCE.max absent"
    [ "$(get "$tmp/$t.flat" nkm.max)" != null ] || fail "$t: nkm.max"
    [ "$(get "$tmp/$t.flat" nic.max)" != null ] || fail "$t: nic.max"
done
# the 12 g run loads the neck more than the 8 g run
awk -v a="$(get "$tmp/NBDL_12g_1607.flat" nij.max)" -v b="$(get "$tmp/NBDL_8g_1587.flat" nij.max)" \
    'BEGIN { exit !(a > b) }' || fail "NBDL: 12 g Nij must exceed 8 g Nij"

# every format of test 1607 gives the same Nij
ref=$(get "$tmp/NBDL_12g_1607.flat" nij.max)
for f in dummy_inputs/isomme/NBDL_12g_1607 dummy_inputs/mat5/NBDL_12g_1607.mat \
         dummy_inputs/mat73/NBDL_12g_1607.mat dummy_inputs/hdf5/NBDL_12g_1607.h5; do
    [ -e "$f" ] || continue
    expect_rc 0 "$bin" criteria "$f" --json
    flat <"$tmp/out" >"$tmp/fmt.flat"
    near "$(get "$tmp/fmt.flat" nij.max)" "$ref" 1e-9 || fail "$f: nij.max $(get "$tmp/fmt.flat" nij.max), csv gives $ref"
done

# ---------------------------------------------------------------- usage, errors, tables

expect_rc 0 "$bin" criteria --help
grep -q '^usage: neckmon criteria INPUT' "$tmp/out" || fail "--help prints the usage"
expect_rc 2 "$bin" criteria
expect_rc 2 "$bin" criteria "$tmp/hand.csv" --bogus
expect_rc 2 "$bin" criteria "$tmp/hand.csv" --dummy NO_SUCH_DUMMY
grep -q '^neckmon: .*H3_50M' "$tmp/err" || fail "unknown dummy: the message names the known sets"
expect_rc 2 "$bin" criteria "$tmp/hand.csv" --nic-window 50,10
expect_rc 2 "$bin" criteria "$tmp/hand.csv" --head-frame sideways
expect_rc 3 "$bin" criteria "$tmp/no_such_file.csv"
grep -q '^neckmon: ' "$tmp/err" || fail "bad input: 'neckmon: ' error on stderr"
printf 'time_s,neckup.fz [N]\n0,1\n0.001,abc\n' >"$tmp/bad.csv"
expect_rc 3 "$bin" criteria "$tmp/bad.csv"
# the tables are found beside the executable from any directory, and through NECKMON_DATA
(cd "$tmp" && "$bin" criteria hand.csv --no-filter --json >"$tmp/out2" 2>"$tmp/err2") || fail "tables not found from another directory: $(cat "$tmp/err2")"
(cd "$tmp" && NECKMON_DATA="$here" "$bin" criteria hand.csv --json >/dev/null 2>&1) || fail "NECKMON_DATA=repo root"
expect_rc 2 "$bin" criteria "$tmp/hand.csv" --tables "$tmp/none.json"
printf '{"nij": {}}\n' >"$tmp/broken.json"
expect_rc 3 "$bin" criteria "$tmp/hand.csv" --tables "$tmp/broken.json"

finish
