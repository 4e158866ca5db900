#!/bin/sh
# CLI tests of `neckmon run --muscles` and `--posture`: the NBDL 8g volunteer test 1587 with the
# muscles passive, active (the seed 003 scheme) and by a schedule file; report.json's muscles
# section; the posture HF and every posture side by side; the usage errors. Run by `make test`
# with NM_BIN set to the built binary.
. "$(dirname "$0")/lib/common.sh" || exit 1
input=dummy_inputs/csv/NBDL_8g_1587.csv

for m in passive active; do
    expect_rc 0 "$bin" run "$input" -o "$tmp/$m" --muscles "$m" --quiet --no-html
done
printf 'time_ms,flexor,extensor\n0,0,0\n60,0,0\n70,1,0.7\n170,1,0.7\n180,0,0\n' >"$tmp/s.csv"
expect_rc 0 "$bin" run "$input" -o "$tmp/file" --muscles "$tmp/s.csv" --quiet --no-html
if have_python; then
    python3 - "$tmp" <<'EOF' || fail "report checks failed"
import json, sys
d = sys.argv[1]
r = {m: json.load(open("%s/%s/report.json" % (d, m))) for m in ("passive", "active", "file")}
for m, rep in r.items():
    mu = rep["muscles"]
    assert len(mu["peaks"]) == 72, m
    assert mu["scheme"] == {"passive": "passive", "active": "active", "file": "schedule"}[m], mu["scheme"]
    assert all(p["peak_force_N"] >= 0 for p in mu["peaks"]), m
assert r["active"]["muscles"]["onset_ms"] == 74 and r["active"]["muscles"]["extensor_ratio"] == 0.7
act = {p["name"]: p for p in r["active"]["muscles"]["peaks"]}
pas = {p["name"]: p for p in r["passive"]["muscles"]["peaks"]}
assert act["stern_mast"]["peak_activation"] > 0.99 and pas["stern_mast"]["peak_activation"] == 0
assert act["splen_cap_sklc6"]["peak_activation"] < 0.71
# the awake neck flexes less than the passive one
fa, fp = r["active"]["head"]["peak_flexion_deg"], r["passive"]["head"]["peak_flexion_deg"]
assert fa < fp - 10, (fa, fp)
print("head flexion: passive %.1f, active %.1f, schedule %.1f deg" % (fp, fa, r["file"]["head"]["peak_flexion_deg"]))
EOF
fi
# a posture, and every posture side by side
expect_rc 0 "$bin" run "$input" -o "$tmp/hf" --posture HF --quiet --no-html
grep -q '"posture":[[:space:]]*"HF"' "$tmp/hf/report.json" || fail "report.json does not name posture HF"
expect_rc 0 "$bin" run "$input" -o "$tmp/all" --posture all --no-html --t-end 0.15
for p in NP TL HF HF_TL; do
    [ -f "$tmp/all/$p/report.json" ] || fail "--posture all: no $p/report.json"
done
grep -q "postures side by side" "$tmp/out" || fail "--posture all printed no table"
[ -f "$tmp/all/postures.json" ] || fail "--posture all: no postures.json"
# usage errors
expect_rc 2 "$bin" run "$input" -o "$tmp/x" --muscles nothing-of-the-kind.csv
grep -q "not passive, active or a readable schedule file" "$tmp/err" || fail "bad --muscles: $(cat "$tmp/err")"
expect_rc 2 "$bin" run "$input" -o "$tmp/x" --posture XX
grep -q "no posture 'XX'" "$tmp/err" || fail "bad --posture: $(cat "$tmp/err")"
expect_rc 2 "$bin" run "$input" -o "$tmp/x" --muscle-level 1.5
printf 'time_ms,flexor\n0,2\n' >"$tmp/bad.csv"
expect_rc 3 "$bin" run "$input" -o "$tmp/x" --muscles "$tmp/bad.csv"
grep -q "bad.csv:2" "$tmp/err" || fail "bad schedule: $(cat "$tmp/err")"
finish
