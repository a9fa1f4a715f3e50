#!/usr/bin/env python3
"""How closely a gyrocast fit follows the measured Allan curve.

Reads the JSON of `gyrocast analyze` (or GET /v1/runs/{id}/analysis) and
prints, per axis, over the taus of the fitted range within [--tau-min,
--tau-max] s: the largest |fit / measured - 1|, the share of taus where
the fitted ADEV lies inside the measured 68.3 % band, and the whole-run
coefficients with their standard errors. These are the figures the issue
"Coefficients you can trust on real gyros" sets bars on (25 %, 60 %).

Given several analyses of replicate runs of one sensor, it also prints per
axis the replicate mean and coefficient of variation (CV) of N and B, and
the ratio of the mean reported standard error to the replicate standard
deviation (1 when the standard errors are honest).

    gyrocast analyze rec.csv --rate 100 --input rate --unit deg/s > a.json
    python3 scripts/dev/fit_check.py a.json --tau-min 0.1 --tau-max 1000
    python3 scripts/dev/fit_check.py run1.json run2.json run3.json ...

Standard library only.
"""
import argparse
import json
import math
import sys


def check(axis, tau_min, tau_max):
    curve = axis["allan"]
    fitted = axis["fit"]["fitted_adev"]
    rows = []
    for i, tau in enumerate(curve["tau_s"]):
        if tau is None or not (tau_min <= tau <= tau_max) or i >= len(fitted):
            continue
        m, f = curve["adev"][i], fitted[i]
        lo, hi = curve["adev_lo"][i], curve["adev_hi"][i]
        if m is None or f is None:
            continue
        inside = (lo is None or f >= lo) and (hi is None or f <= hi)
        rows.append((tau, abs(f / m - 1.0), inside))
    if not rows:
        return None
    worst = max(rows, key=lambda r: r[1])
    return {
        "taus": len(rows),
        "max_rel_dev": worst[1],
        "at_tau_s": worst[0],
        "in_band": sum(r[2] for r in rows) / len(rows),
    }


def replicates(docs):
    """Per axis name: replicate mean, CV and SE / spread of N and B."""
    by_axis = {}
    for doc in docs:
        for axis in doc["axes"]:
            by_axis.setdefault(axis["name"], []).append(axis)
    for name, axes in by_axis.items():
        parts = []
        for term in ("N", "B"):
            values = [a["coefficients"].get(term) for a in axes]
            ses = [(a.get("fit") or {}).get("std_error", {}) or {} for a in axes]
            ses = [s.get(term) for s in ses]
            got = [v for v in values if v is not None]
            if len(got) < 2:
                parts.append(f"{term}: resolved in {len(got)} of {len(values)} runs")
                continue
            mean = sum(got) / len(got)
            sd = math.sqrt(sum((v - mean) ** 2 for v in got) / (len(got) - 1))
            se = [s for s in ses if s is not None]
            ratio = (sum(se) / len(se)) / sd if se and sd > 0 else float("nan")
            parts.append(
                f"{term} mean {mean:.5g} CV {100 * sd / mean:.1f} % "
                f"SE/spread {ratio:.2f} ({len(got)} of {len(values)} runs)"
            )
        print(f"{name} over {len(axes)} runs: " + "; ".join(parts))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("analysis", nargs="+", help="analysis JSON files, or - for stdin")
    ap.add_argument("--tau-min", type=float, default=0.0)
    ap.add_argument("--tau-max", type=float, default=math.inf)
    a = ap.parse_args()
    docs = [json.load(sys.stdin if f == "-" else open(f)) for f in a.analysis]
    for file, doc in zip(a.analysis, docs):
        if len(docs) > 1:
            print(f"== {file}")
        for axis in doc["axes"]:
            c = check(axis, a.tau_min, a.tau_max)
            coefs = axis.get("coefficients") or {}
            se = (axis.get("fit") or {}).get("std_error") or {}
            terms = "  ".join(
                f"{k}={coefs.get(k)!s:.8}±{se.get(k)!s:.6}" for k in "QNBKR"
            )
            if c is None:
                print(f"{axis['name']}: no taus in range")
                continue
            print(
                f"{axis['name']}: {c['taus']} taus, max |fit/measured-1| = "
                f"{100 * c['max_rel_dev']:.1f} % at {c['at_tau_s']:.4g} s, "
                f"in band {100 * c['in_band']:.0f} %"
            )
            print(f"   {terms}")
    if len(docs) > 1:
        replicates(docs)


if __name__ == "__main__":
    main()
