# The preamble and helpers shared by the CLI test scripts tests/cli/*.sh. Not a test itself, and
# in a folder of its own for that: tools/run_tests.sh runs every tests/cli/*.sh as a test. Each
# script sources it first thing, before any cd,
#     . "$(dirname "$0")/lib/common.sh" || exit 1
# and ends with `finish`. It sets -u, goes to the repository root and defines:
#   here       the repository root, the current directory from then on
#   bin        the neckmon binary as an absolute path: the script's first argument if given, else
#              $NM_BIN (what `make test` sets), else build/neckmon; a relative one is taken from
#              the repository root
#   nm_script  the script's file name, run.sh say (the closing line; nm_run.XXXXXX the temporary
#              folder's name)
#   tmp        a fresh temporary folder; `cleanup` removes it on exit, INT and TERM (a script
#              that leaves more behind, a background watcher say, redefines cleanup)
#   fails      the number of failed checks so far
#   fail MSG...           print "FAIL: MSG" and count a failure, then go on
#   fatal MSG...          print "FAIL: MSG" and exit 1 at once (what follows cannot run)
#   expect_rc RC CMD...   run CMD with its stdout in $tmp/out and its stderr in $tmp/err; fail
#                         (naming CMD and the start of its stderr) unless it exits with RC
#   have_python           true when python3 is on PATH
#   finish                "run.sh: all checks passed", or "run.sh: N failure(s)" and exit 1
# All of these are global, as are nm_bin and expect_rc's want and got: a script keeps off them.
# POSIX sh: make test runs the scripts with sh (dash).

set -u

here=$(cd "$(dirname "$0")/../.." && pwd) || exit 1
cd "$here" || exit 1
nm_script=$(basename "$0")

nm_bin=${1:-${NM_BIN:-build/neckmon}}
case "$nm_bin" in
    /*) bin=$nm_bin ;;
    *) bin="$here/$nm_bin" ;;
esac

tmp=$(mktemp -d "${TMPDIR:-/tmp}/nm_${nm_script%.sh}.XXXXXX") || exit 1
cleanup() {
    rm -rf "$tmp"
}
trap cleanup EXIT INT TERM
fails=0

fail() {
    echo "FAIL: $*"
    fails=$((fails + 1))
}

fatal() {
    echo "FAIL: $*"
    exit 1
}

# a command's exit code: expect_rc RC CMD...
expect_rc() {
    want=$1
    shift
    "$@" >"$tmp/out" 2>"$tmp/err"
    got=$?
    [ "$got" -eq "$want" ] || fail "'$*' exited $got, expected $want: $(head -c 300 "$tmp/err")"
}

have_python() {
    command -v python3 >/dev/null 2>&1
}

finish() {
    if [ "$fails" -ne 0 ]; then
        echo "$nm_script: $fails failure(s)"
        exit 1
    fi
    echo "$nm_script: all checks passed"
}
