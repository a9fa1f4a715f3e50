#!/usr/bin/env python3
"""Coverage of gyrocast's 68.3 % intervals on simulated gyros.

For each regime, simulates seeds with `gyrocast simulate` (three axes each,
random coefficients in the regime's range), analyses them with
`gyrocast analyze`, and counts how often `fit.interval_68` (whole run) and
each frame's `interval_68` hold the true coefficient, over resolved terms
only. A calibrated interval covers 68.3 %; with K cases the count's own
standard error is about sqrt(0.68 * 0.32 / K).

    python3 scripts/reference/coverage.py --seeds 30
    python3 scripts/reference/coverage.py --regime mems --seeds 10

Needs only numpy and a release build (`cargo build --release`).
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINARY = os.path.join(ROOT, "target", "release", "gyrocast")
TERMS = ["Q", "N", "B", "K", "R"]


def log_uniform(rng, lo, hi):
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


def regime(name, rng):
    """Simulation arguments, true coefficients and analysis arguments."""
    if name == "laser":
        # Quantization-dominated ring-laser-like gyro: angle increments at 500 Hz.
        truth = {"Q": log_uniform(rng, 0.3, 1.0), "N": log_uniform(rng, 0.003, 0.01),
                 "B": log_uniform(rng, 0.002, 0.01)}
        rate, duration, kind, unit = 500.0, 1800.0, "increment", "arcsec"
        extra = []
    elif name == "fog":
        truth = {"N": log_uniform(rng, 0.005, 0.05), "B": log_uniform(rng, 0.02, 0.2)}
        rate, duration, kind, unit = 200.0, 7200.0, "rate", "deg/h"
        extra = []
    elif name in ("mems", "mems_gm"):
        # K at 2-5 B puts the B-K crossing at 190-1200 s, inside 2 h (the
        # ADIS16405 has K about 2.5 B).
        b = log_uniform(rng, 5.0, 40.0)
        truth = {"N": log_uniform(rng, 0.1, 0.5), "B": b, "K": b * rng.uniform(2.0, 5.0)}
        rate, duration, kind, unit = 100.0, 7200.0, "rate", "deg/h"
        extra = []
        if name == "mems_gm":
            # A modest hump: peak GM ADEV (about 0.66 sigma) at 0.3-0.6 of
            # the flicker floor (0.664 B).
            sigma = truth["B"] * rng.uniform(0.3, 0.6)
            tau_c = log_uniform(rng, 5.0, 50.0)
            extra = ["--gauss-markov", f"{sigma}:{tau_c}"]
    else:
        raise ValueError(name)
    sim = ["--rate", str(rate), "--duration-s", str(duration), "--input", kind, "--unit", unit,
           "--format", "f64le"] + [f"--{t.lower()}={v}" for t, v in truth.items()] + extra
    ana = ["--rate", str(rate), "--input", kind, "--unit", unit, "--format", "f64le", "--axes", "3"]
    return sim, truth, ana


def covered(block, truth):
    """(term, covered?, estimate) for every resolved term of one fit."""
    out = []
    for t, v in truth.items():
        iv = block.get("interval_68", {}).get(t)
        est = block["coefficients"].get(t)
        if iv is None or est is None:
            continue
        out.append((t, iv[0] <= v <= iv[1], est))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--regime", action="append",
                    help="laser, fog, mems or mems_gm (repeatable; default all)")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "coverage"))
    ap.add_argument("--binary", default=BINARY, help="gyrocast executable [target/release/gyrocast]")
    a = ap.parse_args()
    regimes = a.regime or ["laser", "fog", "mems", "mems_gm"]
    os.makedirs(a.out, exist_ok=True)
    print(f"binary {a.binary}")
    for name in regimes:
        rng = np.random.default_rng(20261216)
        whole = {t: [] for t in TERMS}
        frames = {t: [] for t in TERMS}
        rel = {t: [] for t in TERMS}
        unresolved = {t: 0 for t in TERMS}
        for seed in range(a.seeds):
            sim, truth, ana = regime(name, rng)
            path = os.path.join(a.out, f"{name}_{seed}.f64")
            subprocess.run([a.binary, "simulate", "--out", path, "--seed", str(1 + 3 * seed)] + sim,
                           check=True, capture_output=True)
            report = json.loads(subprocess.run([a.binary, "analyze", path] + ana, check=True,
                                               capture_output=True).stdout)
            for axis in report["axes"]:
                for t, ok, est in covered(axis["fit"], truth):
                    whole[t].append(ok)
                    rel[t].append(est / truth[t] - 1.0)
                for t in truth:
                    if axis["fit"]["coefficients"].get(t) is None:
                        unresolved[t] += 1
                for f in axis["frames"]:
                    for t, ok, _ in covered(f, truth):
                        frames[t].append(ok)
            os.remove(path)
        print(f"regime {name}: {a.seeds} seeds x 3 axes")
        for t in TERMS:
            if not whole[t] and not frames[t] and not unresolved[t]:
                continue
            w = np.array(whole[t], dtype=float)
            f = np.array(frames[t], dtype=float)
            r = np.array(rel[t])
            line = f"  {t}: whole-run coverage "
            line += f"{100 * w.mean():.1f} % of {len(w)}" if len(w) else "- of 0"
            line += f" (unresolved {unresolved[t]})"
            if len(r):
                line += f", bias {100 * r.mean():+.1f} %, rms {100 * np.sqrt(np.mean(r ** 2)):.1f} %"
            line += f"; per-frame coverage {100 * f.mean():.1f} % of {len(f)}" if len(f) else "; no resolved frames"
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
