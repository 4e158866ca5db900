#!/bin/sh
# CLI test of the cache of loaded models (src/model/cache.c, README "Speed"): `neckmon run`
# twice with NECKMON_CACHE set: the first parses the deck and writes the entry ("model_cache":
# "miss" in report.json's timing), the second takes the model from it ("hit"), and the two
# runs' files are the same (report.json but its timing). XDG_CACHE_HOME and HOME give the
# folder when NECKMON_CACHE is unset; NECKMON_CACHE=off writes nothing. Run by `make test`.
. "$(dirname "$0")/lib/common.sh" || exit 1
input=dummy_inputs/csv/NBDL_8g_1649.csv

# the run's timing.model_cache: cache_state DIR
cache_state() {
    sed -n 's/.*"model_cache":[[:space:]]*"\([a-z]*\)".*/\1/p' "$1/report.json"
}

run_with() { # run_with OUTDIR VAR=VALUE...: neckmon run with those variables
    out=$1; shift
    expect_rc 0 env "$@" "$bin" run "$input" -o "$out" --quiet
}

run_with "$tmp/a" NECKMON_CACHE="$tmp/cache"
[ "$(cache_state "$tmp/a")" = miss ] || fail "first run: model_cache '$(cache_state "$tmp/a")', not miss"
n=$(ls "$tmp/cache" 2>/dev/null | grep -c '^model-.*\.bin$')
[ "$n" = 1 ] || fail "one cache entry expected in $tmp/cache, found $n"
run_with "$tmp/b" NECKMON_CACHE="$tmp/cache"
[ "$(cache_state "$tmp/b")" = hit ] || fail "second run: model_cache '$(cache_state "$tmp/b")', not hit"
for f in timeseries.h5 report.html; do
    cmp -s "$tmp/a/$f" "$tmp/b/$f" || fail "$f differs between the run that parsed the deck and the cached one"
done
if have_python; then
    python3 - "$tmp/a/report.json" "$tmp/b/report.json" <<'PY' || fail "report.json differs beyond its timing"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:])
for r in (a, b):
    r.pop("timing"); r["solver"].pop("wall_s", None)
assert a == b
PY
fi

# a damaged entry: ignored, the deck parsed, the entry written again
for e in "$tmp"/cache/model-*.bin; do printf 'x' | dd of="$e" bs=1 seek=3000 conv=notrunc 2>/dev/null; done
run_with "$tmp/c" NECKMON_CACHE="$tmp/cache"
[ "$(cache_state "$tmp/c")" = miss ] || fail "damaged entry: model_cache '$(cache_state "$tmp/c")', not miss"
cmp -s "$tmp/a/timeseries.h5" "$tmp/c/timeseries.h5" || fail "timeseries.h5 differs after a damaged entry"
run_with "$tmp/d" NECKMON_CACHE="$tmp/cache"
[ "$(cache_state "$tmp/d")" = hit ] || fail "rewritten entry: model_cache '$(cache_state "$tmp/d")', not hit"

# the default folders, and off
run_with "$tmp/e" -u NECKMON_CACHE XDG_CACHE_HOME="$tmp/xdg"
[ -n "$(ls "$tmp/xdg/neckmon" 2>/dev/null)" ] || fail "nothing cached under \$XDG_CACHE_HOME/neckmon"
run_with "$tmp/f" -u NECKMON_CACHE -u XDG_CACHE_HOME HOME="$tmp/home"
[ -n "$(ls "$tmp/home/.cache/neckmon" 2>/dev/null)" ] || fail "nothing cached under \$HOME/.cache/neckmon"
run_with "$tmp/g" NECKMON_CACHE=off HOME="$tmp/home2"
[ "$(cache_state "$tmp/g")" = off ] || fail "NECKMON_CACHE=off: model_cache '$(cache_state "$tmp/g")'"
[ ! -e "$tmp/home2" ] || fail "NECKMON_CACHE=off wrote $tmp/home2"
finish
