#!/usr/bin/env python3
"""Accuracy of gyrocast's IEEE 952 fit against the allan-variance 1.0 anchor.

Simulates seeds with the gyrocast simulator (examples/fit_eval.rs), fits them
with gyrocast (all weightings) and with allan_variance.compute_avar +
estimate_parameters, and prints RMS relative errors of N, B, K.

    python3 scripts/reference/fit_eval.py --case whole --seeds 40
    python3 scripts/reference/fit_eval.py --case dynamic --seeds 10

Units: the anchor's parameters are in the data's units with tau in s. For a
rate in deg/h: white (deg/h) sqrt(s) -> N = white / 60 deg/sqrt(h); flicker is
already B (its column carries 2 ln2/pi); walk (deg/h)/sqrt(s) -> K = 60 walk.
Increments in deg with input_type='increment' give deg/s: multiply by 3600.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np
import allan_variance as av

TERMS = ["N", "B", "K"]


def anchor_fit(rate_dph, dt):
    tau, avar = av.compute_avar(rate_dph, dt)
    params, _ = av.estimate_parameters(tau, avar)
    return {"N": params["white"] / 60.0, "B": params["flicker"], "K": params["walk"] * 60.0}


def resolved(est, true):
    """Pairs whose estimate is resolved (a number; null is not resolved)."""
    pairs = [(e, t) for e, t in zip(est, true) if e is not None and np.isfinite(e)]
    return np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])


def rms_rel(est, true):
    e, t = resolved(est, true)
    return float(np.sqrt(np.mean(((e - t) / t) ** 2))) if len(e) else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", choices=["whole", "dynamic"], default="whole")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out", default="target/fit_eval")
    ap.add_argument("--per-decade", type=int, default=10)
    ap.add_argument("--skip-sim", action="store_true")
    a = ap.parse_args()
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    run = ["cargo", "run", "--quiet", "--release", "--example", "fit_eval", "--"]
    if not a.skip_sim:
        subprocess.run(run + ["simulate", "--case", a.case, "--seeds", str(a.seeds), "--out", a.out],
                       check=True, cwd=root)
    manifest = os.path.join(root, a.out, a.case + ".json")
    subprocess.run(run + ["fit", "--manifest", manifest, "--per-decade", str(a.per_decade)],
                   check=True, cwd=root)
    items = json.load(open(manifest))
    ours = {o["file"]: o for o in json.load(open(os.path.join(root, a.out, a.case + "_ours.json")))}
    # The shipped command line on the same files: what a user (and any
    # external check) runs, so the whole path (parse, units, frames, grid,
    # noise identification, fit) is measured, not only the fit function.
    binary = os.path.join(root, "target", "release", "gyrocast")
    subprocess.run(["cargo", "build", "--quiet", "--release"], check=True, cwd=root)
    cli = {}
    for it in items:
        path = os.path.join(root, a.out, it["file"])
        n = os.path.getsize(path) // 8
        if it["kind"] == "increment_deg":
            kind, unit, frame_s = "increment", "deg", it["frame_samples"] / it["sample_rate_hz"]
        else:
            kind, unit, frame_s = "rate", "deg/h", n / it["sample_rate_hz"]
        out = subprocess.run([binary, "analyze", path, "--rate", str(it["sample_rate_hz"]), "--input", kind,
                              "--unit", unit, "--format", "f64le", "--frame-s", str(frame_s)],
                             check=True, capture_output=True, cwd=root)
        axis = json.loads(out.stdout)["axes"][0]
        cli[it["file"]] = [f["coefficients"] for f in axis["frames"]]

    truth = {t: [] for t in TERMS}
    est = {"anchor": {t: [] for t in TERMS}}
    for it in items:
        data = np.fromfile(os.path.join(root, a.out, it["file"]), dtype="<f8")
        dt = 1.0 / it["sample_rate_hz"]
        scale = 3600.0 / dt if it["kind"] == "increment_deg" else 1.0
        frames = data.reshape(-1, it["frame_samples"])
        o = ours[it["file"]]
        for f, frame in enumerate(frames):
            tr = it["truth"][f]
            for t in TERMS:
                truth[t].append(tr[t])
            if it["kind"] == "increment_deg":
                tau, avar = av.compute_avar(frame, dt, input_type="increment")
                p, _ = av.estimate_parameters(tau, avar)
                an = {"N": p["white"] * 60.0, "B": p["flicker"] * 3600.0, "K": p["walk"] * 3600.0 * 60.0}
            else:
                an = anchor_fit(frame * scale, dt)
            for t in TERMS:
                est["anchor"][t].append(an[t])
            est.setdefault("cli", {t: [] for t in TERMS})
            for t in TERMS:
                est["cli"][t].append(cli[it["file"]][f][t])
            for w, fits in o["fits"]:
                est.setdefault(w, {t: [] for t in TERMS})
                for t in TERMS:
                    est[w][t].append(fits[f][t])
        # Standard-error calibration: |z| of the default fit.
    print(f"case={a.case} seeds={a.seeds} points={len(truth['N'])} grid=log:{a.per_decade}")
    base = {t: rms_rel(est["anchor"][t], truth[t]) for t in TERMS}
    print(f"{'method':<10}" + "".join(f"{t + ' rms':>10}{t + ' ratio':>10}{t + ' bias':>9}" for t in TERMS))
    for name, e in est.items():
        row = f"{name:<10}"
        for t in TERMS:
            r = rms_rel(e[t], truth[t])
            got, tr = resolved(e[t], truth[t])
            bias = float(np.mean(got / tr - 1.0)) if len(got) else float("nan")
            row += f"{r:>10.4f}{r / base[t]:>10.3f}{bias:>9.4f}"
            if len(got) < len(e[t]):
                row += f" ({len(e[t]) - len(got)} {t} unresolved)"
        print(row)
    # Coverage of the reported standard errors (default weighting).
    z = {t: [] for t in TERMS}
    for it in items:
        o = ours[it["file"]]
        fits = dict((w, fl) for w, fl in o["fits"])["model_edf"]
        for f, se in enumerate(o["std_error"]):
            for t in TERMS:
                if se is not None and se[t] is not None and se[t] > 0 and fits[f][t] is not None:
                    z[t].append((fits[f][t] - it["truth"][f][t]) / se[t])
    print("std_error calibration, RMS z (1 = calibrated): " +
          ", ".join(f"{t} {np.sqrt(np.mean(np.square(z[t]))):.2f}" for t in TERMS if z[t]))


if __name__ == "__main__":
    sys.exit(main())
