#!/bin/sh
# report.html in a real browser: `neckmon run` on the NBDL 12g volunteer test 1607 writes the
# page; headless Chromium (Debian's chromium package) loads it with no console message and no
# script error, and the page's own check (every plot has a non-empty box) reports "ok N" for its
# N plots; a screenshot shows the plots (tools/png_check.py: not blank, several hue families).
# Also: the page is self-contained and under 1 MB, --no-html writes none, and
# examples/read_results.py compiles (and runs, where h5py and matplotlib are installed).
# Run by `make test` with NM_BIN set. Without chromium this FAILS, saying so: CI installs it.
. "$(dirname "$0")/lib/common.sh" || exit 1
input=dummy_inputs/csv/NBDL_12g_1607.csv

# headless Chromium with a throw-away profile of its own (chrome NAME ARGS...); 60 s at most
chrome() {
    profile=$1
    shift
    timeout 60 chromium --headless --disable-gpu --no-sandbox --no-first-run --disable-extensions \
        --disable-dev-shm-usage --user-data-dir="$tmp/profile-$profile" "$@"
}

command -v chromium >/dev/null 2>&1 ||
    fatal "chromium is not installed: the browser test of report.html needs Debian's" \
          "chromium package (apt-get install chromium; make deps and .ci/run install it)"
have_python || fatal "python3 is needed for tools/png_check.py"

# ---------------------------------------------------------------- the page

"$bin" run "$input" -o "$tmp/r" --quiet >"$tmp/out" 2>&1 || fail "neckmon run failed: $(head -c 300 "$tmp/out")"
page="$tmp/r/report.html"
[ -s "$page" ] || fatal "no report.html"
size=$(wc -c <"$page")
[ "$size" -lt 1000000 ] || fail "report.html is $size bytes, expected under 1 MB"
grep -Eiq '(src|href)="?(https?:)?//' "$page" && fail "report.html refers to the network: $(grep -Eio '(src|href)="?(https?:)?//[^" ]*' "$page" | head -3)"
grep -Eiq '<(link|img|iframe|object|embed)[ >]|<script[^>]* src=' "$page" && fail "report.html loads a resource"
nplots=$(grep -o '<svg id="[^"]*" class="plot"' "$page" | wc -l)
[ "$nplots" -ge 15 ] || fail "report.html has $nplots plots, expected at least 15"
ls "$tmp/r" | grep -q tmp && fail "temporary files left in the output folder: $(ls "$tmp/r")"

# ---------------------------------------------------------------- the browser

# the DOM after the scripts ran (with the console on stderr) and a screenshot, side by side
start=$(date +%s)
chrome dom --enable-logging=stderr --v=0 --dump-dom "file://$page" >"$tmp/dom.html" 2>"$tmp/chrome.err" &
dom_pid=$!
chrome shot --hide-scrollbars --window-size=1200,3000 --screenshot="$tmp/page.png" "file://$page" \
    >"$tmp/shot.out" 2>&1 || fail "chromium --screenshot failed: $(tail -c 400 "$tmp/shot.out")"
wait "$dom_pid" || fail "chromium --dump-dom failed: $(tail -c 400 "$tmp/chrome.err")"
echo "html.sh: chromium took $(( $(date +%s) - start )) s for the page and the screenshot"

# no script error, every plot drawn, nothing on the console
check=$(sed -n 's/.*<html[^>]* data-nm-check="\([^"]*\)".*/\1/p' "$tmp/dom.html" | head -n 1)
[ "$check" = "ok $nplots" ] || fail "the page's check says '$check', expected 'ok $nplots'"
grep -q 'CONSOLE' "$tmp/chrome.err" && fail "console messages: $(grep 'CONSOLE' "$tmp/chrome.err" | head -5)"

# the screenshot shows the plots
if [ -s "$tmp/page.png" ]; then
    python3 tools/png_check.py "$tmp/page.png" --min-width 1200 --min-height 3000 --min-ink 0.03 \
        --min-colours 4 || fail "the screenshot does not show the plots"
else
    fail "no screenshot written"
fi

# ---------------------------------------------------------------- --no-html

"$bin" run "$input" -o "$tmp/r2" --quiet --no-html >"$tmp/out" 2>&1 || fail "--no-html run failed: $(head -c 300 "$tmp/out")"
[ -f "$tmp/r2/report.json" ] || fail "--no-html: no report.json"
[ -e "$tmp/r2/report.html" ] && fail "--no-html wrote report.html"

# ---------------------------------------------------------------- examples/read_results.py

python3 -c 'import sys; compile(open(sys.argv[1]).read(), sys.argv[1], "exec")' examples/read_results.py ||
    fail "examples/read_results.py does not compile"
py=""
for p in python3 /usr/bin/python3; do # Debian's python3-h5py is for /usr/bin/python3
    if "$p" -c 'import h5py, matplotlib' >/dev/null 2>&1; then
        py=$p
        break
    fi
done
if [ -n "$py" ]; then
    MPLBACKEND=Agg "$py" examples/read_results.py "$tmp/r/timeseries.h5" --out "$tmp/strain.png" \
        >"$tmp/ex.out" 2>&1 || fail "examples/read_results.py failed: $(tail -c 400 "$tmp/ex.out")"
    [ -s "$tmp/strain.png" ] || fail "examples/read_results.py wrote no plot"
    want=$(python3 -c 'import json, sys
l = max(json.load(open(sys.argv[1]))["ligaments"], key=lambda l: l["peak_strain"])
print("%s: peak strain %.1f %%" % (l["name"], 100 * l["peak_strain"]))' "$tmp/r/report.json")
    grep -qF "$want" "$tmp/ex.out" || fail "examples/read_results.py says '$(head -n 1 "$tmp/ex.out")', report.json '$want'"
else
    echo "html.sh: h5py or matplotlib absent: examples/read_results.py checked for syntax only"
fi

finish
