#!/usr/bin/env python3
"""Reference figures for rip's linear design and loop margins, from python-control.

For every example model with a [plant], this runs `rip analyze MODEL --json`, takes the matrices rip
designs on (the continuous A, B and the ZOH Ad, Bd, input the motor voltage) and the loop broken at
the actuator (margins.loop: L(z) = C (zI - A)^-1 B), and writes
rip-model/tests/fixtures/design/<model file stem>.json with

- control.lqr(A, B, Q, R) and control.dlqr(Ad, Bd, Q, R) gains, Q and R as below;
- control.place(A, B, poles_s) and control.place(Ad, Bd, exp(poles_s T));
- control.stability_margins(L, returnall=True) on the discrete loop: every crossing, each checked
  against L evaluated from the state space (see the comment in reference()).

The Rust test `design::tests::matches_python_control` compares rip's figures to these to 1e-6
relative. Re-run after changing an example or the linearisation:

    cargo build && python3 scripts/design_reference.py            # or --rip path/to/rip

Needs python-control 0.10 (tested with 0.10.2), numpy and scipy.
"""

import argparse
import json
import math
import pathlib
import subprocess
import sys

import control
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
OUT = ROOT / "rip-model" / "tests" / "fixtures" / "design"
# The weights of examples/state-feedback.toml's comment: state [arm, arm rate, tilt, tilt rate], per V^2.
Q = [1000.0, 10.0, 1e4, 10.0]
R = 1.0
# Continuous poles (1/s) for place; the discrete request is exp(p T).
POLES_S = [complex(-6, 3), complex(-6, -3), complex(-15, 0), complex(-20, 0)]


def cplx(values):
    return [[float(np.real(v)), float(np.imag(v))] for v in values]


def floats(values):
    return [float(v) for v in np.atleast_1d(values)]


def finite(v):
    """JSON has no NaN or infinity: those become null."""
    if isinstance(v, dict):
        return {k: finite(x) for k, x in v.items()}
    if isinstance(v, list):
        return [finite(x) for x in v]
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def reference(rip, model):
    out = subprocess.run([rip, "analyze", str(model), "--json"], capture_output=True, text=True, check=True)
    an = json.loads(out.stdout)
    t = an["period_s"]
    a, b = np.array(an["A"]), np.array(an["B"])
    cl = an["closed_loop"]
    ad, bd = np.array(cl["Ad"]), np.array(cl["Bd"])
    qm, rm = np.diag(Q), np.array([[R]])
    k_c, _, _ = control.lqr(a, b, qm, rm)
    k_d, _, _ = control.dlqr(ad, bd, qm, rm)
    poles_z = [complex(np.exp(p * t)) for p in POLES_S]
    fixture = {
        "generated_by": "scripts/design_reference.py",
        "python_control": control.__version__,
        "model": an["model"],
        "file": str(model.relative_to(ROOT)),
        "period_s": t,
        "A": an["A"], "B": an["B"], "Ad": cl["Ad"], "Bd": cl["Bd"],
        "bridge_gain_v_per_command": cl["bridge_gain_v_per_command"],
        "q": Q, "r": R,
        "lqr_k": floats(k_c[0]),
        "dlqr_k": floats(k_d[0]),
        "poles_s": cplx(POLES_S), "poles_z": cplx(poles_z),
        "place_k": floats(control.place(a, b, POLES_S)[0]),
        "place_z_k": floats(control.place(ad, bd, poles_z)[0]),
    }
    m = an["margins"]
    if m is not None:
        lp = m["loop"]
        sys_l = control.ss(np.array(lp["A"]), np.array(lp["B"]), np.array(lp["C"]), np.zeros((1, 1)), t)
        # python-control's polynomial method goes wrong on this loop's poles at z = 0 (the
        # controller's delays) and at z = 1 (the free arm angle): on the state space it called a
        # gain crossover a phase crossover and missed others; on the transfer function with those
        # factors cancelled it is right except for crossings born of the imperfect cancellation
        # at z = 1. So every crossing it reports is checked against L evaluated directly from the
        # state space, and only the ones that hold are kept as references ("rejected" lists the
        # rest, for the record).
        tf_l = control.minreal(control.ss2tf(sys_l), tol=1e-9, verbose=False)
        gm, pm, _sm, w180, wc, _ws = control.stability_margins(tf_l, returnall=True)

        def at(w):
            return complex(sys_l(np.exp(1j * w * t)))

        phase, gain, rejected = [], [], []
        for w, g in sorted(zip(w180, gm)):
            v = at(w)
            if np.isfinite(v) and abs(np.angle(-v)) < 1e-6 and abs(g * abs(v) - 1) < 1e-6:
                phase.append([float(w), float(g)])
            else:
                rejected.append({"phase_crossover_omega": float(w), "gain_margin": float(g), "L": [v.real, v.imag]})
        for w, p in sorted(zip(wc, pm)):
            v = at(w)
            if abs(abs(v) - 1) < 1e-6:
                gain.append([float(w), float(p)])
            else:
                rejected.append({"gain_crossover_omega": float(w), "phase_margin_deg": float(p), "L": [v.real, v.imag]})
        g, p, wg, wp = control.margin(tf_l)
        fixture["margins"] = {
            "phase_crossovers": phase,
            "gain_crossovers": gain,
            "rejected": rejected,
            # control.margin's pick, unchecked; null for an infinite margin or a missing crossing.
            "margin_summary_unchecked": [None if not np.isfinite(v) else float(v) for v in (g, p, wg, wp)],
        }
    return fixture


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rip", default=str(ROOT / "target" / "debug" / "rip"), help="the rip binary")
    args = ap.parse_args()
    OUT.mkdir(parents=True, exist_ok=True)
    for model in sorted((ROOT / "examples").glob("*.toml")):
        if "[plant" not in model.read_text():
            continue
        fixture = reference(args.rip, model)
        path = OUT / f"{model.stem}.json"
        path.write_text(json.dumps(finite(fixture), indent=1, allow_nan=False) + "\n")
        print(f"wrote {path.relative_to(ROOT)}", file=sys.stderr)


if __name__ == "__main__":
    main()
