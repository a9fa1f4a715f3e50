#!/usr/bin/env python3
"""Why no rule for model=auto is within 5 % of the best baseline on both flat
and drifting histories: the mean-or-line frontier.

Each history is 60 points of a true coefficient (flat, or a linear drift of
0.2, 0.4 or 0.6 of its level over the 60 points, either sign) plus 11 %
normal noise with a known standard error, forecast 30 steps ahead. A rule
that forecasts with the line when the slope's |t| exceeds c, and with the
training mean otherwise, is scored by its mean absolute error against the
truth over the horizon, divided by that of the best fixed baseline of the
family (mean on flat, line on drifts). Printed for each c: both ratios.
Lower c serves drifts, higher c serves flat; the smaller of the two worst
cases is the best any such rule can do. auto's 1.5 ln(n) penalty per
parameter is |t| > sqrt(1.5 ln 60) = 2.48.

    python3 scripts/reference/selection_frontier.py --histories 4000

Standard library only.
"""
import argparse
import math
import random

N, H, REL = 60, 30, 0.11


def forecasts(x):
    """Training mean, the line's forecast and the slope's t."""
    n = len(x)
    tm = (n - 1) / 2
    ym = sum(x) / n
    sxx = sum((i - tm) ** 2 for i in range(n))
    slope = sum((i - tm) * (v - ym) for i, v in enumerate(x)) / sxx
    # The standard error is known (REL of the level), as auto's chi2 uses.
    t = slope / (REL * ym / math.sqrt(sxx))
    line = [ym + slope * (i - tm) for i in range(n, n + H)]
    return ym, line, t


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--histories", type=int, default=4000, help="per drift")
    ap.add_argument("--thresholds", default="2.0,2.25,2.48,2.75,3.0")
    a = ap.parse_args()
    cs = [float(c) for c in a.thresholds.split(",")]
    rng = random.Random(952)
    families = {"flat": [0.0], "drift": [0.2, -0.2, 0.4, -0.4, 0.6, -0.6]}
    for name, drifts in families.items():
        err = {c: 0.0 for c in cs}
        base = {"mean": 0.0, "line": 0.0}
        for drift in drifts:
            truth = [1.0 + drift * i / N for i in range(N + H)]
            for _ in range(a.histories):
                x = [v + rng.gauss(0.0, REL * v) for v in truth[:N]]
                mean, line, t = forecasts(x)
                future = truth[N:]
                e_mean = sum(abs(v - mean) for v in future) / H
                e_line = sum(abs(v - p) for v, p in zip(future, line)) / H
                base["mean"] += e_mean
                base["line"] += e_line
                for c in cs:
                    err[c] += e_line if abs(t) > c else e_mean
        best = min(base.values())
        print(f"{name}: " + ", ".join(f"|t| > {c}: {err[c] / best:.3f}" for c in cs))


if __name__ == "__main__":
    main()
