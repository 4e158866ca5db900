#!/bin/sh
# CLI tests of `neckmon batch --resume`: a batch killed with SIGKILL half-way (the batch and the
# test running in it), then resumed, ends with the outputs of an uninterrupted batch; no file
# under its final name is ever truncated (a watcher parses every JSON file and checks every HDF5
# file's length against its superblock while the batch runs and after the kill); a changed input
# or a changed setting runs its tests again. Run by `make test` with NM_BIN set.
. "$(dirname "$0")/lib/common.sh" || exit 1
watcher=""
cleanup() { # lib/common.sh's, and the torn-file watcher stopped
    [ -n "$watcher" ] && kill "$watcher" 2>/dev/null
    rm -rf "$tmp"
}

mkdir -p "$tmp/in"
cp dummy_inputs/csv/*.csv "$tmp/in/"
n_tests=$(ls "$tmp/in" | wc -l)

# ---------------------------------------------------------------- the uninterrupted batch

"$bin" batch "$tmp/in" -o "$tmp/a" -j 2 >"$tmp/a.out" 2>&1 || fail "the uninterrupted batch failed: $(tail -n 5 "$tmp/a.out")"

# ---------------------------------------------------------------- a watcher for torn files

# every file under its final name must be whole: JSON that parses, HDF5 as long as its superblock says
if have_python; then
    python3 - "$tmp/b" "$tmp/stop" >"$tmp/watch.log" 2>&1 <<'EOF' &
import json, os, struct, sys, time
root, stop = sys.argv[1], sys.argv[2]
def h5_whole(p):
    with open(p, "rb") as f:
        head = f.read(48)
    size = os.path.getsize(p)
    if head[:8] != b"\x89HDF\r\n\x1a\n":
        return False
    v = head[8]
    off = {0: 40, 1: 44}.get(v, 28)
    return struct.unpack("<Q", head[off:off + 8])[0] == size
scans = 0
while not os.path.exists(stop):
    for d, _, files in os.walk(root):
        for f in files:
            if ".tmp." in f:
                continue
            p = os.path.join(d, f)
            try:
                if f.endswith(".json"):
                    json.load(open(p))
                elif f.endswith(".h5") and not h5_whole(p):
                    print("torn:", p)
            except FileNotFoundError:
                pass                      # renamed over or removed while scanning
            except ValueError as e:
                print("torn:", p, e)
    scans += 1
    time.sleep(0.002)
print("scans", scans)
EOF
    watcher=$!
fi

# ---------------------------------------------------------------- killed half-way

setsid "$bin" batch "$tmp/in" -o "$tmp/b" -j 2 >"$tmp/b1.out" 2>&1 &
pgid=$!
i=0
while [ $i -lt 3000 ]; do
    n=$(ls "$tmp"/b/*/.neckmon-batch.json 2>/dev/null | wc -l)
    [ "$n" -ge 6 ] && break
    i=$((i + 1))
    sleep 0.01
done
kill -KILL "-$pgid" 2>/dev/null || fail "the batch ended before it could be killed"
wait "$pgid" 2>/dev/null
sleep 0.2
done_before=$(ls "$tmp"/b/*/.neckmon-batch.json 2>/dev/null | wc -l)
[ "$done_before" -ge 6 ] && [ "$done_before" -lt "$n_tests" ] ||
    fail "killed after $done_before of $n_tests tests: not half-way"
[ -e "$tmp/b/summary.json" ] && fail "a killed batch has a summary"

# ---------------------------------------------------------------- resumed

"$bin" batch "$tmp/in" -o "$tmp/b" -j 2 --resume >"$tmp/b2.out" 2>&1 || fail "the resumed batch failed: $(tail -n 5 "$tmp/b2.out")"
skipped=$(grep -c '^\[.*: complete from before, skipped$' "$tmp/b2.out")
[ "$skipped" -eq "$done_before" ] || fail "resume skipped $skipped tests, $done_before were complete"
grep -q "$n_tests tests, $n_tests ok, 0 failed ($done_before complete from before, skipped)" "$tmp/b2.out" ||
    fail "resume: closing line $(grep 'tests,' "$tmp/b2.out")"
if [ -n "$watcher" ]; then
    touch "$tmp/stop"
    wait "$watcher"
    watcher=""
    grep -q '^torn' "$tmp/watch.log" && fail "a torn file was seen: $(grep '^torn' "$tmp/watch.log" | head -n 3)"
    grep -q '^scans' "$tmp/watch.log" || fail "the watcher did not run: $(cat "$tmp/watch.log")"
fi

# the same files, and the same content but for the wall times
if have_python; then
    python3 tests/cli/batch_same.py "$tmp/a" "$tmp/b" || fail "the resumed outputs differ from the uninterrupted ones"
else
    (cd "$tmp/a" && find . -type f | sort) >"$tmp/a.files"
    (cd "$tmp/b" && find . -type f | sort) >"$tmp/b.files"
    cmp -s "$tmp/a.files" "$tmp/b.files" || fail "the resumed batch's files differ"
fi

# ---------------------------------------------------------------- resumed again, and changes

cp "$tmp/b/summary.json" "$tmp/b.summary"
"$bin" batch "$tmp/in" -o "$tmp/b" --resume --quiet || fail "a resume with nothing to do failed"
cmp -s "$tmp/b.summary" "$tmp/b/summary.json" || fail "a resume with nothing to do changed summary.json"
printf '# changed\n' >>"$tmp/in/NBDL_8g_1590.csv"
"$bin" batch "$tmp/in" -o "$tmp/b" --resume -j 2 >"$tmp/b3.out" 2>&1
grep -q "($((n_tests - 1)) complete from before, skipped)" "$tmp/b3.out" ||
    fail "a changed input: $(grep 'tests,' "$tmp/b3.out")"
grep -q '^\[[0-9]*/[0-9]*\] NBDL_8g_1590: ok' "$tmp/b3.out" || fail "the changed input did not run again"
"$bin" batch "$tmp/in/NBDL_8g_1587.csv" "$tmp/in/NBDL_8g_1588.csv" -o "$tmp/b" --resume --t-end 0.1 >"$tmp/b4.out" 2>&1
grep -q '^\[.*skipped$' "$tmp/b4.out" && fail "a changed setting (--t-end) skipped tests: $(grep skipped "$tmp/b4.out")"
grep -q '2 tests, 2 ok, 0 failed' "$tmp/b4.out" || fail "--t-end rerun: $(tail -n 3 "$tmp/b4.out")"
# the integrator's settings are part of a test's settings too
"$bin" batch "$tmp/in/NBDL_8g_1587.csv" -o "$tmp/b" --resume --t-end 0.1 --rtol 1e-5 >"$tmp/b5.out" 2>&1
grep -q '^\[.*skipped$' "$tmp/b5.out" && fail "a changed setting (--rtol) skipped tests: $(grep skipped "$tmp/b5.out")"
grep -q '1 tests, 1 ok, 0 failed' "$tmp/b5.out" || fail "--rtol rerun: $(tail -n 3 "$tmp/b5.out")"
grep -q '"rtol":[[:space:]]*1e-05' "$tmp/b/NBDL_8g_1587/report.json" || fail "--rtol did not reach the run"
"$bin" batch "$tmp/in/NBDL_8g_1587.csv" -o "$tmp/b" --resume --t-end 0.1 --rtol 1e-5 >"$tmp/b6.out" 2>&1
grep -q '(1 complete from before, skipped)' "$tmp/b6.out" || fail "same --rtol did not resume: $(tail -n 2 "$tmp/b6.out")"

cat "$tmp/watch.log" 2>/dev/null | sed "s/^/watcher: /"
finish
