#!/usr/bin/env python3
"""Solver accuracy against a tight reference, on real tests (README "Speed").

For each input and muscle setting, runs `neckmon run` at a reference setting (bdf-schur at
rtol 1e-9, atol scale 1e-3) and at each candidate (solver, rtol, atol scale), and prints, per
candidate, the solver steps and the largest differences from the reference over the inputs:
peak head flexion and extension relative to T1 (deg) and every ligament's peak strain
(absolute strain). Issue 4's accuracy target is 0.01 deg and 1e-3.

usage: tools/solver_accuracy.py [NECKMON] [--inputs A,B,..] [--cand solver:rtol:atol,...]
"""
import json, os, subprocess, sys, tempfile

BIN = "build/neckmon"
INPUTS = ["dummy_inputs/isomme/NBDL_12g_1607", "dummy_inputs/isomme/NBDL_8g_1587",
          "dummy_inputs/csv/NBDL_12g_1613.csv", "dummy_inputs/csv/NBDL_8g_1649.csv"]
MUSCLES = ["passive", "active"]
REF = ("bdf-schur", 1e-9, 1e-3)
CANDS = [("bdf-schur", 1e-5, 0.2), ("bdf-schur", 1e-4, 1.0), ("bdf-schur", 1e-4, 0.2),
         ("bdf-schur", 3e-5, 0.5), ("bdf-schur", 2e-4, 1.0)]


def run(inp, muscles, cand, tmp):
    out = os.path.join(tmp, "out")
    cmd = [BIN, "run", inp, "-o", out, "--quiet", "--no-html", "--muscles", muscles,
           "--solver", cand[0], "--rtol", repr(cand[1]), "--atol-scale", repr(cand[2])]
    subprocess.run(cmd, check=True)
    with open(os.path.join(out, "report.json")) as f:
        r = json.load(f)
    lig = {l["name"]: l["peak_strain"] for l in r["ligaments"]}
    return r["head"], lig, r["solver"]["stats"]["steps"], r["solver"]["wall_s"]


def main():
    global BIN, INPUTS, CANDS
    args = sys.argv[1:]
    while args:
        a = args.pop(0)
        if a == "--inputs":
            INPUTS = args.pop(0).split(",")
        elif a == "--cand":
            CANDS = [(s, float(r), float(t)) for s, r, t in
                     (c.split(":") for c in args.pop(0).split(","))]
        else:
            BIN = a
    with tempfile.TemporaryDirectory() as tmp:
        worst = {c: [0.0, 0.0, 0, 0.0] for c in CANDS}
        for inp in INPUTS:
            for mus in MUSCLES:
                rh, rl, rsteps, _ = run(inp, mus, REF, tmp)
                for c in CANDS:
                    h, l, steps, wall = run(inp, mus, c, tmp)
                    dh = max(abs(h["peak_flexion_deg"] - rh["peak_flexion_deg"]),
                             abs(h["peak_extension_deg"] - rh["peak_extension_deg"]))
                    dl = max(abs(l[k] - rl[k]) for k in rl)
                    w = worst[c]
                    w[0], w[1] = max(w[0], dh), max(w[1], dl)
                    w[2] += steps
                    w[3] += wall
                    print(f"{os.path.basename(inp):18s} {mus:7s} {c[0]} rtol {c[1]:g} atol x{c[2]:g}:"
                          f" {steps:5d} steps (ref {rsteps}), {1e3 * wall:6.1f} ms,"
                          f" head {dh:.4f} deg, strain {dl:.2e}", flush=True)
        print("\nworst over the inputs (target: 0.01 deg, 1e-3 strain):")
        for c, w in worst.items():
            print(f"  {c[0]} rtol {c[1]:g} atol x{c[2]:g}: head {w[0]:.4f} deg, strain {w[1]:.2e},"
                  f" {w[2]} steps, {1e3 * w[3]:.0f} ms in all")


if __name__ == "__main__":
    main()
