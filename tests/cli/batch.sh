#!/bin/sh
# CLI tests of `neckmon batch`: every dummy_inputs/ test (all five formats) beside deliberately
# broken inputs: each good test processed, each broken one listed with its error, exit 3; unique
# run folders for inputs that share a name; @list files, folders, patterns; --no-html; a test
# past --timeout and a test that crashes (a signal) fail alone; --threads passed on; the usage
# errors.
# Run by `make test` with NM_BIN set to the built binary.
. "$(dirname "$0")/lib/common.sh" || exit 1
ulimit -c 0 2>/dev/null

# ---------------------------------------------------------------- the broken inputs

mkdir -p "$tmp/broken"
: >"$tmp/broken/empty.csv"
printf 'time_s,t1.x [m]\n0,1\n0.001,abc\n' >"$tmp/broken/bad_number.csv"
printf 'time_s,head.ax [m/s^2]\n0,1\n0.001,2\n0.002,3\n' >"$tmp/broken/no_t1.csv"
head -c 3000 dummy_inputs/hdf5/NBDL_12g_1607.h5 >"$tmp/broken/truncated.h5"
printf 'MATLAB 5.0 MAT-file, this is not one\001\002\003' >"$tmp/broken/garbage.mat"

# ---------------------------------------------------------------- every example and the broken

out="$tmp/all"
expect_rc 3 "$bin" batch dummy_inputs/csv/*.csv dummy_inputs/hdf5 dummy_inputs/mat5 \
    dummy_inputs/mat73 dummy_inputs/isomme "$tmp/broken" "$tmp/missing.csv" "$tmp/nomatch_*.mat" \
    dummy_inputs/csv/NBDL_8g_1587.csv -o "$out" -j 2
cp "$tmp/out" "$tmp/all.out"
n_lines=$(grep -c '^\[[0-9]*/35\] ' "$tmp/all.out")
[ "$n_lines" -eq 35 ] || fail "expected one progress line per test (35), got $n_lines"
grep -q '35 tests, 28 ok, 7 failed' "$tmp/all.out" || fail "closing line: $(tail -n 12 "$tmp/all.out")"
for f in summary.json summary.csv index.html; do
    [ -s "$out/$f" ] || fail "no $f"
done
[ "$(wc -l <"$out/summary.csv")" -eq 36 ] || fail "summary.csv: $(wc -l <"$out/summary.csv") lines, expected 36"
leftover=$(find "$out" -name '*.tmp.*' | head -n 3)
[ -z "$leftover" ] || fail "temporary files left: $leftover"
for d in NBDL_12g_1607 NBDL_12g_1607_csv NBDL_12g_1607_h5 mat5_NBDL_12g_1607_mat \
         mat73_NBDL_12g_1607_mat NBDL_8g_1649; do
    [ -s "$out/$d/report.json" ] && [ -s "$out/$d/timeseries.h5" ] && [ -s "$out/$d/.neckmon-batch.json" ] ||
        fail "run folder $d incomplete: $(ls -a "$out/$d" 2>&1 | tr '\n' ' ')"
done
for d in empty bad_number no_t1 truncated garbage missing; do
    [ -e "$out/$d/report.json" ] && fail "failed test $d left a report"
done
[ "$(grep -c 'report.json">' "$out/index.html")" -ge 28 ] || fail "index.html does not link 28 reports"
grep -q 'class="sortable"' "$out/index.html" || fail "index.html: no sortable table"
grep -q 'Nij against the model' "$out/index.html" || fail "index.html: no comparison"

if have_python; then
    python3 - "$out" "$tmp" <<'EOF' || fail "summary.json checks failed"
import json, os, sys
out, tmp = sys.argv[1], sys.argv[2]
s = json.load(open(os.path.join(out, "summary.json")))
assert s["schema"] == "neckmon-batch-1", s["schema"]
assert s["counts"] == {"tests": 35, "ok": 28, "failed": 7}, s["counts"]
rows = {t["name"]: t for t in s["tests"]}
assert len(rows) == 35, "run-folder names are not unique"
ok = [t for t in s["tests"] if t["status"] == "ok"]
for t in ok:
    assert t["error"] is None and t["report"] == t["name"] + "/report.json", t
    assert isinstance(t["nij"], float) and t["nij_mode"] in ("NTE", "NTF", "NCE", "NCF"), t
    assert t["dummy"] == "VM" and t["format"] in ("csv", "hdf5", "mat", "isomme"), t
    assert t["head_peak_flexion_deg"] > 10 and t["runtime_s"] > 0, t
    assert len(t["worst_ligaments"]) == 3 and t["max_ligament_strain"] > 0, t
    r = json.load(open(os.path.join(out, t["report"])))
    assert abs(r["criteria"]["nij"]["max"] - t["nij"]) < 1e-12
formats = sorted(set(t["format"] for t in ok))
assert formats == ["csv", "hdf5", "isomme", "mat"], formats
failed = {t["name"]: t["error"] for t in s["tests"] if t["status"] == "failed"}
expect = {"empty": "empty.csv", "bad_number": "bad_number.csv:3", "no_t1": "t1",
          "truncated": "truncated.h5", "garbage": "garbage.mat", "missing": "missing.csv",
          "nomatch__": "matches no file"}
assert sorted(failed) == sorted(expect), sorted(failed)
for name, what in expect.items():
    assert what in failed[name], (name, failed[name])
assert failed["bad_number"].startswith("bad input: "), failed["bad_number"]
# the same inputs by their real paths once: NBDL_8g_1587.csv was named twice
assert sum(1 for t in s["tests"] if t["input"].endswith("csv/NBDL_8g_1587.csv")) == 1
g = s["comparison"]["groups"]
assert [x["dummy"] for x in g] == ["all", "VM"], [x["dummy"] for x in g]
assert g[0]["tests"] == 28 and g[0]["spearman_nij_max_strain"]["n"] == 28, g[0]
EOF
else
    grep -q '"failed":	7' "$out/summary.json" || fail "summary.json: not 7 failed"
fi
grep -q 'bad_number.csv:3' "$out/summary.csv" || fail "summary.csv: the bad file's error is not listed"

# index.html in a real browser: a click on the Nij header twice sorts descending, n/a last
browser=$(command -v chromium || command -v chromium-browser || true)
if [ -n "$browser" ] && have_python; then
    python3 - "$out/index.html" "$out/sorted.html" <<'EOF'
import sys
page = open(sys.argv[1]).read()
click = ("<script>var th = [].slice.call(document.querySelectorAll('table.sortable th'))"
         ".filter(function (h) { return h.textContent === 'Nij'; })[0]; th.click(); th.click();"
         "var col = [].indexOf.call(th.parentNode.children, th);"
         "document.title = 'order ' + [].slice.call(document.querySelector('table.sortable').tBodies[0]"
         ".rows).map(function (r) { return r.cells[col].textContent; }).join(' ');</script></body>")
open(sys.argv[2], "w").write(page.replace("</body>", click))
EOF
    timeout 120 "$browser" --headless --no-sandbox --disable-gpu --dump-dom "file://$out/sorted.html" \
        2>/dev/null | sed -n 's/.*<title>order \([^<]*\)<.*/\1/p' >"$tmp/order"
    python3 - "$tmp/order" <<'EOF' || fail "index.html: the Nij column does not sort: $(head -c 200 "$tmp/order")"
import sys
v = open(sys.argv[1]).read().split()
nums = [float(x) for x in v if x != "n/a"]
assert len(v) == 35 and len(nums) == 28, len(v)
assert nums == sorted(nums, reverse=True), nums
assert v[28:] == ["n/a"] * 7, v[28:]
EOF
    rm -f "$out/sorted.html"
else
    echo "batch.sh: no chromium, index.html's sorting not checked in a browser"
fi

# ---------------------------------------------------------------- lists, folders, --no-html

printf '# two tests\n\ndummy_inputs/csv/NBDL_8g_1587.csv\n  dummy_inputs/csv/NBDL_8g_1588.csv\n' >"$tmp/list.txt"
expect_rc 0 "$bin" batch "@$tmp/list.txt" -o "$tmp/list" --no-html --t-end 0.05 -j 1
grep -q '2 tests, 2 ok, 0 failed' "$tmp/out" || fail "@list: $(cat "$tmp/out")"
[ -e "$tmp/list/index.html" ] && fail "--no-html wrote index.html"
[ -s "$tmp/list/NBDL_8g_1588/report.json" ] || fail "@list: no report for the second test"
expect_rc 3 "$bin" batch "@$tmp/no_such_list.txt" -o "$tmp/nolist" --t-end 0.05
grep -q 'cannot read the list file' "$tmp/nolist/summary.csv" || fail "an unreadable list is not listed"

# ---------------------------------------------------------------- a timeout, a crash

expect_rc 3 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/slow" --timeout 0.001
grep -q 'timed out after 0.001 s' "$tmp/slow/summary.csv" || fail "--timeout: $(cat "$tmp/slow/summary.csv")"
[ -e "$tmp/slow/NBDL_8g_1587" ] && fail "a test killed by the timeout left its folder: $(ls -a "$tmp/slow/NBDL_8g_1587")"

# SIGABRT sent to the first test's child (the sanitizers leave SIGABRT alone) stands for a
# crash inside a reader: that test fails naming the signal, the others run
"$bin" batch dummy_inputs/csv/*.csv -o "$tmp/crash" -j 1 --quiet >"$tmp/crash.out" 2>&1 &
pid=$!
killed=0
i=0
while [ $i -lt 500 ] && [ $killed -eq 0 ]; do
    for c in $(cat /proc/$pid/task/$pid/children 2>/dev/null); do
        kill -ABRT "$c" 2>/dev/null && killed=1 && break
    done
    i=$((i + 1))
    [ $killed -eq 0 ] && sleep 0.01
done
wait $pid
rc=$?
[ $killed -eq 1 ] || fail "no test child seen to crash"
[ $rc -eq 3 ] || fail "a crashed test: exit $rc, expected 3"
n_crash=$(grep -c 'crashed: Aborted (signal 6)' "$tmp/crash/summary.csv")
n_ok=$(grep -c ',ok,' "$tmp/crash/summary.csv")
[ "$n_crash" -eq 1 ] && [ "$n_ok" -eq 19 ] || fail "crash: $n_crash crashed, $n_ok ok (expected 1, 19)"
grep -q 'failed: crashed' "$tmp/crash.out" || fail "--quiet does not print the crashed test"

# ---------------------------------------------------------------- usage

expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv
grep -q -- '-o DIR' "$tmp/err" || fail "no -o: message $(cat "$tmp/err")"
expect_rc 2 "$bin" batch -o "$tmp/u"
expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/u" -j 0
expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/u" --timeout -1
expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/u" --bogus
expect_rc 0 "$bin" batch --help
grep -q 'exit codes: 0 every test ran, 3 some failed' "$tmp/out" || fail "--help: no exit codes"
# --threads passes on to the runs: the same files with the outputs on a second thread or not
for th in 1 2; do
    expect_rc 0 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/th$th" --no-html -j 1 \
        --t-end 0.1 --threads $th
done
h1=$(find "$tmp/th1" -name timeseries.h5) h2=$(find "$tmp/th2" -name timeseries.h5)
[ -n "$h1" ] && [ -n "$h2" ] || fail "--threads: no timeseries.h5 ($h1, $h2)"
cmp -s "$h1" "$h2" || fail "batch --threads 1 and 2 differ"
expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/th3" --threads 3
grep -q "threads is 1 or 2" "$tmp/err" || fail "--threads 3: $(cat "$tmp/err")"
expect_rc 2 "$bin" batch dummy_inputs/csv/NBDL_8g_1587.csv -o "$tmp/u" --mpi   # make test: no MPI
grep -q 'make MPI=1' "$tmp/err" || fail "--mpi without MPI: $(cat "$tmp/err")"
[ -e "$tmp/u" ] && fail "a usage error created the output folder"

finish
