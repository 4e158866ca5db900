#!/bin/sh
# CLI tests of `neckmon rate` (ISO/TS 18571): real files in, scores and messages out.
# Run by `make test` with NM_BIN set to the built binary; exits nonzero when a check fails.
#
# Inputs: the NBDL volunteer test 1607 in dummy_inputs/ (CSV and ISO-MME) and the NBDL 12 g head
# pitch corridor table of ../shared/reference/validation/nbdl_frontal (time_ms, mean,
# mean_minus_1sd, mean_plus_1sd in deg, no units in its header; +pitch = flexion there).
. "$(dirname "$0")/lib/common.sh" || exit 1
shared=${NM_SHARED:-../shared}
nbdl="$shared/reference/validation/nbdl_frontal/NBDL_12g_frontal_Head_YrotDisp_pointwise_mean_sd.csv"
csv=dummy_inputs/csv/NBDL_12g_1607.csv
mme=dummy_inputs/isomme/NBDL_12g_1607

# rate RC ARGS...: run `neckmon rate ARGS` into $tmp/out and $tmp/err, check its exit code
rate() {
    want=$1
    shift
    expect_rc "$want" "$bin" rate "$@"
}

# the first value of "KEY": in the JSON on $tmp/out (cJSON prints one key a line)
val() {
    sed -n "s/^[[:space:]]*\"$1\":[[:space:]]*\"\{0,1\}\([^\",]*\)\"\{0,1\},\{0,1\}\$/\1/p" "$tmp/out" | head -n 1
}

# awk test on numbers: is EXPR (a b c ...) true
holds() {
    expr=$1
    shift
    awk -v a="${1:-}" -v b="${2:-}" -v c="${3:-}" -v d="${4:-}" -v e="${5:-}" \
        "BEGIN { exit !(a != \"\" && ($expr)) }"
}

# ---------------------------------------------------------------- a file against itself: 1.000

rate 0 "$csv" "$csv" --test-channel head.ry --ref-channel head.ry
grep -q '^overall   R *1\.000   excellent$' "$tmp/out" || fail "self rating: the table must show R 1.000 excellent: $(grep overall "$tmp/out")"
for s in 'corridor  Z' 'phase     E_P' 'magnitude E_M' 'slope     E_S'; do
    grep -q "^$s *1\.000 " "$tmp/out" || fail "self rating: '$s' must be 1.000"
done
grep -q '^phase shift +0.000 ms: none' "$tmp/out" || fail "self rating: no phase shift"
# the same test in two formats, the channel by ISO code, as JSON
rate 0 "$csv" "$mme" --test-channel head.ry --ref-channel 11HEAD0000VMANY0 --json
for k in corridor phase magnitude slope overall; do
    holds 'a == 1' "$(val $k)" || fail "CSV against ISO-MME of one test: $k $(val $k), expected 1"
done
[ "$(val grade)" = excellent ] || fail "self rating: grade $(val grade)"
holds 'a == 0' "$(val phase_shift_ms)" || fail "self rating: phase_shift_ms $(val phase_shift_ms)"
# the standard's 10 kHz over the common 0 .. 299 ms, or the reference's own 2 kHz samples
holds 'a == 2991' "$(val samples)" || fail "10 kHz grid: $(val samples) samples, expected 2991"
rate 0 "$csv" "$csv" --test-channel head.x --ref-channel head.x --ref-sampling --json
holds 'a == 599' "$(val samples)" || fail "--ref-sampling: $(val samples) samples, expected 599"
[ "$(val test_interpolated)" = false ] || fail "--ref-sampling: nothing to interpolate"

# ---------------------------------------------------------------- NBDL 12 g head pitch: mean against +1 SD

rate 0 "$nbdl" "$nbdl" --test-channel mean --ref-channel mean_plus_1sd --json
r_mean=$(val overall)
z=$(val corridor) ep=$(val phase) em=$(val magnitude) es=$(val slope)
holds 'a > 0.5 && a < 0.99' "$r_mean" || fail "mean against +1SD: R $r_mean, expected below 1 (and not poor)"
holds 'a < 1 && b < 1 && c < 1 && d < 1' "$z" "$ep" "$em" "$es" || fail "mean against +1SD: every sub-score below 1 ($z $ep $em $es)"
holds 'e - (0.4 * a + 0.2 * (b + c + d)) < 1e-9 && (0.4 * a + 0.2 * (b + c + d)) - e < 1e-9' "$z" "$ep" "$em" "$es" "$r_mean" ||
    fail "R $r_mean is not 0.4 Z + 0.2 (E_P + E_M + E_S) of $z $ep $em $es"
case "$(val grade)" in excellent | good | fair | poor) ;; *) fail "grade '$(val grade)'" ;; esac
grep -q 'without a unit read as dimensionless' "$tmp/out" || fail "the unitless columns must be warned about in the JSON"
# -1 SD is further from +1 SD than the mean is
rate 0 "$nbdl" "$nbdl" --test-channel mean_minus_1sd --ref-channel mean_plus_1sd --json
holds 'a < b' "$(val overall)" "$r_mean" || fail "-1SD against +1SD rates $(val overall), not below mean against +1SD ($r_mean)"
# the table gives the same R to three places
rate 0 "$nbdl" "$nbdl" --test-channel mean --ref-channel mean_plus_1sd
grep -q "^overall   R *$(awk -v r="$r_mean" 'BEGIN { printf "%.3f", r }') " "$tmp/out" || fail "table R differs from JSON R $r_mean"
grep -q '^warning: .*without a unit' "$tmp/out" || fail "table: the unitless columns must be warned about"

# test 1607 against the 12 g mean: degrees and the opposite sign convention given on the command line
rate 0 "$csv" "$nbdl" --test-channel head.ry --ref-channel mean --ref-unit deg --ref-scale -1 --json
holds 'a > 0.9' "$(val overall)" || fail "1607 against the 12 g mean (deg, sign flipped): R $(val overall), expected > 0.9"
holds 'a > -10 && a < 10' "$(val phase_shift_ms)" || fail "1607 against the 12 g mean: shift $(val phase_shift_ms) ms"
grep -q '"unit":[[:space:]]*"rad"' "$tmp/out" && ! grep -q 'units not checked' "$tmp/out" || fail "--ref-unit deg: the reference is in rad and the units checked"
# without the sign flip the curves are mirror images
rate 0 "$csv" "$nbdl" --test-channel head.ry --ref-channel mean --ref-unit deg --json
holds 'a < 0.5' "$(val overall)" || fail "1607 against the unflipped mean: R $(val overall), expected poor"
# an interval in ms: 50 .. 250 ms at 10 kHz
rate 0 "$nbdl" "$nbdl" --test-channel mean --ref-channel mean_plus_1sd --t-start 50ms --t-end 0.25 --json
holds 'a == 2001' "$(val samples)" || fail "--t-start 50ms --t-end 0.25: $(val samples) samples, expected 2001"
holds 'a == 0.05' "$(val t_start_s)" || fail "--t-start 50ms: t_start_s $(val t_start_s)"

# ---------------------------------------------------------------- errors

rate 3 "$nbdl" "$nbdl" --test-channel mean --ref-channel no_such_curve
grep -q "^neckmon: .*no_such_curve.*no reference channel 'no_such_curve'.*mean_plus_1sd" "$tmp/err" ||
    fail "bad channel: the message must name it and list the channels: $(cat "$tmp/err")"
grep -q "NBDL_12g_frontal_Head_YrotDisp_pointwise_mean_sd.csv" "$tmp/err" || fail "bad channel: the message must name the file"
rate 2 "$nbdl" "$nbdl" --ref-channel mean
grep -q '3 channels: choose the test channel with --test-channel.*mean_minus_1sd' "$tmp/err" || fail "several channels: $(cat "$tmp/err")"
rate 3 "$csv" "$csv" --test-channel head.ry --ref-channel head.x
grep -q "the test is in rad, the reference '11HEAD0000VMDSX0'.* in m" "$tmp/err" || fail "units: $(cat "$tmp/err")"
rate 2 "$csv" "$csv" --test-channel head.ry --ref-channel head.ry --t-start 0.2 --t-end 0.4
grep -q 'reaches outside' "$tmp/err" || fail "interval outside the data: $(cat "$tmp/err")"
rate 2 "$csv" "$csv" --test-channel head.ry --ref-channel head.ry --test-unit deg
rate 3 "$tmp/none.csv" "$csv"
rate 2
rate 2 "$csv"
rate 2 "$csv" "$csv" "$csv"
rate 2 "$csv" "$csv" --bogus
rate 2 "$csv" "$csv" --t-start abc
rate 2 "$csv" "$csv" --t-start 5kg
rate 0 --help
grep -q '^usage: neckmon rate TEST REF' "$tmp/out" || fail "--help prints the usage"
"$bin" --help | grep -q '^  rate ' || fail "neckmon --help lists rate"

finish
