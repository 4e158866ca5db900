#!/bin/sh
# CLI tests of `neckmon run`: the NBDL 12g volunteer test 1607 in, report.json and timeseries.h5
# out, in the drive modes t1 and t1-head; t1-neckload on a small test with upper-neck load cell
# channels (NBDL has none: the error names them); results.mat with --mat; the usage and
# bad-input exits. Run by `make test` with NM_BIN set to the built binary.
. "$(dirname "$0")/lib/common.sh" || exit 1
input=dummy_inputs/csv/NBDL_12g_1607.csv

# check report.json: check_report FILE SAMPLES [MODE [INPUT]] (python3 when there is one, else grep)
check_report() {
    if have_python; then
        python3 - "$1" "$2" "${3:-t1}" "${4:-NBDL_12g_1607.csv}" <<'EOF' || fail "$1: report checks failed"
import json, sys
r = json.load(open(sys.argv[1]))
mode, name = sys.argv[3], sys.argv[4]
used = dict(((c["role"], c["use"]), c) for c in r["input"]["channels_used"])
need = ["schema", "input", "mode", "model", "solver", "criteria", "head", "ligaments", "warnings"]
missing = [k for k in need if k not in r]
assert not missing, "missing keys %s" % missing
assert r["schema"] == "neckmon-report-1", r["schema"]
assert r["mode"] == mode, r["mode"]
assert r["input"]["format"] == "csv" and r["input"]["file"].endswith(name), r["input"]["file"]
t1 = "t1.ry" if name.startswith("NBDL") else "t1.ax"
assert (t1, "t1-drive") in used, "%s not listed as used: %s" % (t1, sorted(used))
if mode == "t1-head":
    assert ("head.ry", "head-drive") in used and ("head.x", "head-drive") in used, sorted(used)
    assert ("head.ax", "head-drive") not in used, "film-type head drive lists the accelerometers"
    assert any("neutral pose relative to T1" in w for w in r["warnings"]), r["warnings"]
else:
    assert not any(u == "head-drive" for _, u in used), sorted(used)
if mode == "t1-neckload":
    for k in ("fx", "fz", "my"):
        assert ("neckup." + k, "neckload-drive") in used, sorted(used)
    assert any("no head body" in w for w in r["warnings"]), r["warnings"]
else:
    assert not any(u == "neckload-drive" for _, u in used), sorted(used)
assert len(r["model"]["sha256"]) == 64
st = r["solver"]["stats"]
assert all(st[k] > 0 for k in ("steps", "rhs_evals", "jac_evals", "lin_setups")), st
assert r["simulation"]["samples"] == int(sys.argv[2]), r["simulation"]["samples"]
tm = r["timing"] # every stage's wall time, output_s set once the results writer is done
for k in ("load_model_tables_s", "import_s", "filter_criteria_s", "kinematics_s", "simulation_s",
          "output_s"):
    assert isinstance(tm[k], (int, float)) and 0 <= tm[k] < 60, (k, tm)
assert tm["simulation_s"] > 0 and tm["output_s"] > 0, tm
h = r["head"]
for k in ("peak_flexion_deg", "t_peak_flexion_s", "peak_extension_deg", "t_peak_extension_s"):
    if mode == "t1-neckload": # no head body: no head peaks
        assert h[k] is None, (k, h[k])
    else:
        assert isinstance(h[k], (int, float)) and h[k] >= 0, (k, h[k])
if mode != "t1-neckload":
    assert h["peak_flexion_deg"] + h["peak_extension_deg"] > 1, "the head did not move"
ligs = r["ligaments"]
assert len(ligs) > 50, len(ligs)
for l in ligs:
    assert set(("name", "type", "level", "side", "peak_strain", "time_s", "peak_force_N")) <= set(l), l
    if mode == "t1-neckload" and ("C0-" in l["level"]): # removed with the head
        assert l["peak_strain"] is None and l["peak_force_N"] is None, l
        continue
    assert 0 <= l["time_s"] <= 0.3 and l["peak_force_N"] >= 0, l
assert max(l["peak_strain"] or 0 for l in ligs) > 0.05, "no ligament stretched"
assert "nij" in r["criteria"], sorted(r["criteria"])
assert any("planar" in w for w in r["warnings"]), r["warnings"]
EOF
    else
        for k in schema input mode model solver criteria head ligaments warnings; do
            grep -q "^	\"$k\":" "$1" || fail "$1: no key $k"
        done
    fi
}

# ---------------------------------------------------------------- the NBDL 12g test

expect_rc 0 "$bin" run "$input" -o "$tmp/r" --quiet
[ -s "$tmp/out" ] && fail "--quiet printed: $(head -c 200 "$tmp/out")"
[ -s "$tmp/err" ] && fail "--quiet wrote to stderr: $(head -c 200 "$tmp/err")"
[ -f "$tmp/r/report.json" ] || fail "no report.json"
[ -f "$tmp/r/timeseries.h5" ] || fail "no timeseries.h5"
check_report "$tmp/r/report.json" 599
# the HDF5 signature, and /time's rows when the HDF5 tools are there
sig=$(od -An -c -N4 "$tmp/r/timeseries.h5" 2>/dev/null | tr -d ' ')
[ "$sig" = "211HDF" ] || fail "timeseries.h5 is not an HDF5 file ($sig)"
if command -v h5ls >/dev/null 2>&1; then
    h5ls "$tmp/r/timeseries.h5/time" | grep -q '{599}' || fail "/time is not 599 rows: $(h5ls "$tmp/r/timeseries.h5/time")"
fi
ls "$tmp/r" | grep -q tmp && fail "temporary files left in the output folder: $(ls "$tmp/r")"

# the summary, and --json on stdout
expect_rc 0 "$bin" run "$input" -o "$tmp/r2" --json
grep -q '^neckmon run: mode t1,' "$tmp/out" || fail "summary: no mode t1: $(head -1 "$tmp/out")"
grep -q 'peak flexion' "$tmp/out" || fail "summary: no head peak flexion"
grep -q 'Nij' "$tmp/out" || fail "summary: no Nij"
grep -q '"schema":	"neckmon-report-1"' "$tmp/out" || fail "--json: report not on stdout"

# --t-end: outputs at the input's samples up to it
expect_rc 0 "$bin" run "$input" -o "$tmp/r3" --t-end 0.1 --quiet
check_report "$tmp/r3/report.json" 201

# the default output folder: the test's name in the current directory
(cd "$tmp" && "$bin" run "$here/$input" --quiet) || fail "run without -o failed"
[ -f "$tmp/NBDL_12g_1607/report.json" ] || fail "default output folder is not ./NBDL_12g_1607"

# ---------------------------------------------------------------- the drive modes t1-head and t1-neckload

# t1-head on NBDL: film-type T1 and head, both relative to the sled
expect_rc 0 "$bin" run "$input" --mode t1-head -o "$tmp/h"
grep -q '^neckmon run: mode t1-head,' "$tmp/out" || fail "t1-head summary: $(head -1 "$tmp/out")"
grep -q 'head relative to T1 (prescribed)' "$tmp/out" || fail "t1-head summary: no prescribed head"
check_report "$tmp/h/report.json" 599 t1-head

# t1-neckload on NBDL: no load cell channels, and the error says which
expect_rc 3 "$bin" run "$input" --mode t1-neckload -o "$tmp/x"
grep -q "mode t1-neckload needs neckup.fx, neckup.fz, neckup.my" "$tmp/err" ||
    fail "t1-neckload without neckup: message $(cat "$tmp/err")"
grep -q "missing neckup.fx, neckup.fz, neckup.my" "$tmp/err" ||
    fail "t1-neckload without neckup: the missing are not named: $(cat "$tmp/err")"
[ -e "$tmp/x/report.json" ] && fail "a failed t1-neckload run left a report"

# t1-neckload on a small test: T1 decelerating by an 8 g, 100 ms half-sine, and the upper-neck
# load of a head held back by the neck (J211: tension +Fz, flexion +My), 1 kHz for 300 ms
awk 'BEGIN {
    print "time_s,t1.ax [m/s^2],t1.az [m/s^2],t1.wy [rad/s],neckup.fx [N],neckup.fz [N],neckup.my [N m]"
    pi = 3.14159265358979
    for (i = 0; i <= 300; i++) {
        t = i / 1000; s = (t <= 0.1) ? sin(pi * t / 0.1) : 0
        printf "%.3f,%.6f,0,0,%.4f,%.4f,%.5f\n", t, -8 * 9.80665 * s, -300 * s, 400 * s, 12 * s
    }
}' >"$tmp/neckload.csv"
expect_rc 0 "$bin" run "$tmp/neckload.csv" --mode t1-neckload -o "$tmp/n"
grep -q '^neckmon run: mode t1-neckload,' "$tmp/out" || fail "t1-neckload summary: $(head -1 "$tmp/out")"
grep -q 'head: not simulated' "$tmp/out" || fail "t1-neckload summary: $(cat "$tmp/out")"
check_report "$tmp/n/report.json" 301 t1-neckload neckload.csv

# ---------------------------------------------------------------- --threads: the same numbers
# the outputs evaluated on a second thread beside the integration (--threads 2) or on the
# integrating one (--threads 1): timeseries.h5 the same byte for byte, with ligaments rupturing
# mid-run (progressive) and with active muscles, and in t1-neckload
for args in "--rupture progressive" "--muscles active"; do
    expect_rc 0 "$bin" run "$input" -o "$tmp/th1" --no-html --threads 1 $args
    expect_rc 0 "$bin" run "$input" -o "$tmp/th2" --no-html --threads 2 $args
    cmp -s "$tmp/th1/timeseries.h5" "$tmp/th2/timeseries.h5" ||
        fail "--threads 1 and 2 differ ($args)"
    [ "$args" != "--rupture progressive" ] ||
        grep -q '"verdict":[[:space:]]*"ruptured"' "$tmp/th1/report.json" ||
        fail "--rupture progressive: no ligament ruptured, the comparison did not cover it"
done
expect_rc 0 "$bin" run "$tmp/neckload.csv" --mode t1-neckload -o "$tmp/thn1" --threads 1
expect_rc 0 "$bin" run "$tmp/neckload.csv" --mode t1-neckload -o "$tmp/thn2" --threads 2
cmp -s "$tmp/thn1/timeseries.h5" "$tmp/thn2/timeseries.h5" ||
    fail "--threads 1 and 2 differ in t1-neckload"
expect_rc 2 "$bin" run "$input" --threads 3 -o "$tmp/x"
grep -q "threads is 1 or 2" "$tmp/err" || fail "--threads 3: message $(cat "$tmp/err")"

# ---------------------------------------------------------------- --mat: results.mat
# a MATLAB 7.3 file (its header) beside timeseries.h5, both holding the criteria's histories and
# the ligaments' crossings (HDF5 keeps link names as text), atomic, absent without --mat; the
# content array by array is checked by tests/unit/test_run.c
expect_rc 0 "$bin" run "$input" -o "$tmp/m" --mat
grep -q "^output: .*$tmp/m/results.mat" "$tmp/out" || fail "the summary does not name results.mat"
grep -q "^output: .*$tmp/m/report.html" "$tmp/out" || fail "the summary does not name report.html"
[ "$(head -c 19 "$tmp/m/results.mat")" = "MATLAB 7.3 MAT-file" ] || fail "results.mat: not MAT 7.3"
ls "$tmp/m" | grep -q '\.tmp\.' && fail "--mat left a temporary file: $(ls "$tmp/m")"
for f in timeseries.h5 results.mat; do
    for name in crossings crossing_levels nij_mode my_oc nic_time; do
        grep -q "$name" "$tmp/m/$f" || fail "$f: no '$name'"
    done
done
grep -q "C0_C1" "$tmp/m/results.mat" || fail "results.mat: no joint C0_C1 (from C0-C1)"
grep -q "t1_ry" "$tmp/m/results.mat" || fail "results.mat: no input t1_ry (from t1.ry)"
expect_rc 3 "$bin" channels "$tmp/m/results.mat" # not a channel file: refused as bad input
[ -e "$tmp/r/results.mat" ] && fail "results.mat written without --mat"
expect_rc 0 "$bin" run "$input" -o "$tmp/nh" --quiet --no-html
grep -q "nij_mode" "$tmp/nh/timeseries.h5" || fail "--no-html: timeseries.h5 lost the criteria histories"
expect_rc 0 "$bin" run --help
grep -q -- "--mat" "$tmp/out" || fail "run --help does not mention --mat"
# the integrator's options reach the solver and its report
expect_rc 0 "$bin" run "$input" -o "$tmp/s" --quiet --no-html --t-end 0.05 --solver bdf-dense-aj \
    --rtol 1e-5 --atol-scale 0.5
grep -q '"name":[[:space:]]*"bdf-dense-aj"' "$tmp/s/report.json" || fail "--solver not in the report"
grep -q '"rtol":[[:space:]]*1e-05' "$tmp/s/report.json" || fail "--rtol not in the report"
grep -q '"atol_scale":[[:space:]]*0.5' "$tmp/s/report.json" || fail "--atol-scale not in the report"
grep -q '"root_returns":[[:space:]]*[1-9]' "$tmp/r/report.json" ||
    fail "no root returns (the limit crossings) in the report's solver statistics"

# ---------------------------------------------------------------- usage and bad input

expect_rc 2 "$bin" run
expect_rc 2 "$bin" run "$input" --bogus
expect_rc 2 "$bin" run "$input" --mode t1-hed -o "$tmp/x"
grep -q "unknown drive mode 't1-hed' (t1, t1-head, t1-neckload)" "$tmp/err" ||
    fail "unknown mode: message $(cat "$tmp/err")"
expect_rc 2 "$bin" run "$input" --t-end 5 -o "$tmp/x"
expect_rc 2 "$bin" run "$input" --t-end abc -o "$tmp/x"
expect_rc 2 "$bin" run "$input" --solver rk9 -o "$tmp/x"
grep -q "solver is bdf-schur" "$tmp/err" || fail "unknown solver: message $(cat "$tmp/err")"
expect_rc 2 "$bin" run "$input" --rtol 1 -o "$tmp/x"
expect_rc 2 "$bin" run "$input" --atol-scale -1 -o "$tmp/x"
printf 'time_s,t1.x [m]\n0,1\n0.001,abc\n' >"$tmp/bad.csv"
expect_rc 3 "$bin" run "$tmp/bad.csv" -o "$tmp/x"
grep -q "bad.csv" "$tmp/err" || fail "bad input: the file is not named: $(cat "$tmp/err")"
printf 'time_s,head.ax [m/s^2]\n0,1\n0.001,2\n0.002,3\n' >"$tmp/not1.csv"
expect_rc 3 "$bin" run "$tmp/not1.csv" -o "$tmp/x"
grep -q "t1" "$tmp/err" || fail "no T1 motion: message does not say t1: $(cat "$tmp/err")"
[ -e "$tmp/x/report.json" ] && fail "a failed run left a report"

finish
