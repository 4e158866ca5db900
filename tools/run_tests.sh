#!/bin/sh
# Run every test binary; print one cmocka summary per binary and a closing total line.
# Usage: tools/run_tests.sh BUILD_DIR TEST_BIN...
build=$1; shift
# the runs' cache of loaded models in the build folder, not the user's (README "The model cache")
case "$build" in /*) NECKMON_CACHE="$build/model-cache" ;; *) NECKMON_CACHE="$(pwd)/$build/model-cache" ;; esac
export NECKMON_CACHE
passed=0; failed=0; failed_bins=""
for t in "$@"; do
    out=$("$t" 2>&1); rc=$?
    printf '%s\n' "$out" | grep -E 'PASSED  \]|FAILED  \] [0-9]' | sed "s|^|$(basename "$t"): |"
    p=$(printf '%s\n' "$out" | sed -n 's/.*\[  PASSED  \] \([0-9]*\) test.*/\1/p' | tail -n 1)
    f=$(printf '%s\n' "$out" | sed -n 's/^\[  FAILED  \] \([0-9]*\) test(s), listed below.*/\1/p' | tail -n 1)
    passed=$((passed + ${p:-0})); failed=$((failed + ${f:-0}))
    if [ $rc -ne 0 ]; then
        [ -z "$f" ] && failed=$((failed + 1))
        failed_bins="$failed_bins $(basename "$t")"
        printf '%s\n' "$out" | tail -n 40
    fi
done
for s in tests/cli/*.sh; do
    [ -f "$s" ] || continue
    if out=$(NM_BIN="$build/neckmon" sh "$s" 2>&1); then
        passed=$((passed + 1)); echo "$(basename "$s"): ok"
    else
        failed=$((failed + 1)); failed_bins="$failed_bins $(basename "$s")"
        echo "$(basename "$s"): FAILED"; printf '%s\n' "$out" | tail -n 40
    fi
done
[ -n "$failed_bins" ] && echo "failing:$failed_bins"
echo "$passed passed, $failed failed"
[ $failed -eq 0 ]
