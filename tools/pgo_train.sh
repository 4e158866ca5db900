#!/bin/sh
# The training runs of the profile-guided build (Makefile, PGO=1): an instrumented neckmon on a
# few bundled tests, so that the compiler knows which branches and loops the real work takes.
# Deliberately not the benchmark's own test (NBDL 1607, bench/bench_run.c): other NBDL tests of
# both series, both importers (ISO-MME and CSV), passive and active muscles, drive modes t1 and
# t1-head, the MAT writer and a small batch. The profile changes no number, only how the code
# is laid out and inlined (-fprofile-use enables no floating-point reassociation; the files of
# passive, active, progressive-rupture, t1-head and --mat runs were compared byte for byte
# against a PGO=0 build when this went in).
# Usage: tools/pgo_train.sh NECKMON_BIN WORK_DIR
set -eu
bin=$1; work=$2
rm -rf "$work"
mkdir -p "$work"
# the model cache (README "The model cache") in the work folder: the first run parses the deck
# and writes the entry, the others take the model from it, so both ways are trained
NECKMON_CACHE="$work/cache"; export NECKMON_CACHE
"$bin" run dummy_inputs/isomme/NBDL_8g_1587 -o "$work/a" --quiet --mat
"$bin" run dummy_inputs/csv/NBDL_12g_1613.csv -o "$work/b" --quiet
"$bin" run dummy_inputs/csv/NBDL_12g_1613.csv -o "$work/c" --quiet --muscles active --no-html
"$bin" run dummy_inputs/csv/NBDL_8g_1649.csv -o "$work/d" --quiet --mode t1-head --no-html
"$bin" batch dummy_inputs/csv/NBDL_8g_1588.csv dummy_inputs/csv/NBDL_12g_1608.csv -o "$work/e" \
    -j 1 --quiet
rm -rf "$work"
