#!/usr/bin/env python3
"""The best any five-term IEEE 952 curve can do on a measured Allan curve:
the largest share of taus at which a non-negative Q, N, B, K, R model lies
inside the measured 68.3 % band, while staying within --max-dev of the
measured ADEV at every tau of [--tau-min, --tau-max].

Both conditions are linear in the squared coefficients x:
lo^2 <= A x <= hi^2 with A the IEEE Std 952-1997 Annex C basis
(3/tau^2, 1/tau, 2 ln2/pi, tau/3, tau^2/2). The largest feasible subset
of the band constraints is then a mixed-integer linear program (one binary
per tau, big-M form), solved exactly by HiGHS through scipy. Whatever the
weighting, no five-term fit of the curve beats this figure: a bar above
it needs a model with more than five terms (or a wider band).

    gyrocast analyze rec.csv --rate 100 --input rate --unit deg/s > a.json
    python3 scripts/reference/five_term_bound.py a.json --tau-min 0.1 --tau-max 1000

Needs `pip install numpy scipy`.
"""
import argparse
import json
import math

import numpy as np
from scipy.optimize import Bounds, LinearConstraint, milp

FLICKER = 2.0 * math.log(2.0) / math.pi


def basis(tau):
    return np.stack([3.0 / tau**2, 1.0 / tau, FLICKER * np.ones_like(tau), tau / 3.0,
                     tau**2 / 2.0], axis=1)


def best_share(tau, adev, lo, hi, max_dev):
    """Largest share of taus in band, or None if no curve meets max_dev."""
    n = len(tau)
    a = basis(tau)
    a = a / np.abs(a).max(axis=0)  # column scaling only: x is not reported
    rows = a / (adev**2)[:, None]  # every constraint relative to the measured AVAR
    big_m = 10.0  # far above any relative AVAR gap a max_dev-bounded curve has
    eye = np.eye(n)
    in_band_lo = LinearConstraint(np.hstack([rows, -big_m * eye]), (lo / adev) ** 2 - big_m, np.inf)
    in_band_hi = LinearConstraint(np.hstack([rows, big_m * eye]), -np.inf, (hi / adev) ** 2 + big_m)
    near = LinearConstraint(np.hstack([rows, 0.0 * eye]), (1.0 - max_dev) ** 2, (1.0 + max_dev) ** 2)
    res = milp(
        c=np.concatenate([np.zeros(5), -np.ones(n)]),
        constraints=[in_band_lo, in_band_hi, near],
        integrality=np.concatenate([np.zeros(5), np.ones(n)]),
        bounds=Bounds(np.zeros(5 + n), np.concatenate([np.full(5, np.inf), np.ones(n)])),
        options={"time_limit": 120},
    )
    if res.x is None:
        return None, res.status
    return -res.fun / n, res.status


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("analysis", nargs="+", help="JSON of gyrocast analyze")
    ap.add_argument("--tau-min", type=float, default=0.1, help="s")
    ap.add_argument("--tau-max", type=float, default=1000.0, help="s")
    ap.add_argument("--max-dev", type=float, default=0.25, help="relative, e.g. 0.25")
    a = ap.parse_args()
    for path in a.analysis:
        with open(path) as f:
            doc = json.load(f)
        parts = []
        for axis in doc["axes"]:
            c = axis["allan"]
            tau = np.array(c["tau_s"], dtype=float)
            keep = (tau >= a.tau_min) & (tau <= a.tau_max)
            cols = [np.array(c[k], dtype=float)[keep] for k in ("adev", "adev_lo", "adev_hi")]
            share, status = best_share(tau[keep], *cols, a.max_dev)
            exact = "" if status == 0 else " (time limit: a lower bound)"
            shown = "no curve within max-dev" if share is None else f"{100 * share:.0f} %{exact}"
            parts.append(f"{axis['name']} {shown}")
        print(f"{path}: best five-term share in band: " + ", ".join(parts))


if __name__ == "__main__":
    main()
