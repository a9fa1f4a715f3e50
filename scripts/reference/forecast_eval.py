#!/usr/bin/env python3
"""How sure gyrocast's forecasts are, measured on simulated coefficient histories.

Each history is a true coefficient plus a per-point estimation error whose
standard error is known (about 11 % of the value, as per-frame N of a
laser-like gyro in 20 s frames). The series is written as value,std_error
pairs, forecast with `gyrocast forecast`, and the forecast is compared with
the truth. Printed, per family (flat, linear drifts, exponential, steps):

- coverage of the true coefficient by the 80 % and 95 % intervals;
- mean absolute error against the truth of the model and of the naive
  baselines (training mean, last value, least-squares line);
- with a holdout: |C against the signal - C against the truth|;
- crossing calibration: of the gyros given p_exceed in 0.7-0.9, the share
  whose true coefficient crosses the threshold within the horizon.

    python3 scripts/reference/forecast_eval.py --seeds 40 --model auto
    python3 scripts/reference/forecast_eval.py --model classic --families linear

Standard library only; needs target/release/gyrocast (cargo build --release).
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINARY = os.path.join(ROOT, "target", "release", "gyrocast")

N_TRAIN, HORIZON, REL_SE = 60, 30, 0.11


def family(name, rng):
    """The true coefficient at indices 0..N_TRAIN+HORIZON-1."""
    n = N_TRAIN + HORIZON
    level = 0.005 * rng.uniform(0.8, 1.25)
    if name == "flat":
        return [level] * n
    if name == "linear":
        drift = rng.choice([0.2, 0.4, 0.6]) * rng.choice([1, -1]) / N_TRAIN
        return [level * (1 + drift * i) for i in range(n)]
    if name == "exponential":
        g = rng.uniform(0.003, 0.01)
        return [level * math.exp(g * i) for i in range(n)]
    if name == "steps":
        at = rng.randrange(N_TRAIN // 3, N_TRAIN - 5)
        jump = rng.choice([0.3, -0.25, 0.5])
        return [level * (1 + (jump if i >= at else 0)) for i in range(n)]
    raise ValueError(name)


def baseline(kind, x, h):
    if kind == "mean":
        return [sum(x) / len(x)] * h
    if kind == "last":
        return [x[-1]] * h
    n = len(x)
    tm, ym = (n - 1) / 2, sum(x) / n
    sxy = sum((i - tm) * (v - ym) for i, v in enumerate(x))
    sxx = sum((i - tm) ** 2 for i in range(n))
    slope = sxy / sxx
    return [ym + slope * (i - tm) for i in range(n, n + h)]


def mae(a, b):
    return sum(abs(x - y) for x, y in zip(a, b)) / len(a)


def pstd(x):
    m = sum(x) / len(x)
    return math.sqrt(sum((v - m) ** 2 for v in x) / len(x))


def run(binary, values, ses, model, extra):
    with tempfile.NamedTemporaryFile("w", suffix=".csv", delete=False) as f:
        for v, s in zip(values, ses):
            f.write(f"{v!r},{s!r}\n")
        path = f.name
    try:
        out = subprocess.run(
            [binary, "forecast", path, "--model", model, "--horizon", str(HORIZON)] + extra,
            check=True, capture_output=True, text=True,
        )
    finally:
        os.unlink(path)
    return json.loads(out.stdout)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--model", default="auto")
    ap.add_argument("--families", default="flat,linear,exponential,steps")
    ap.add_argument("--binary", default=BINARY)
    a = ap.parse_args()
    crossing_bins = []
    for name in a.families.split(","):
        in80 = in95 = total = 0
        errors = {"model": [], "mean": [], "last": [], "linear": []}
        c_gaps = []
        chosen = {}
        for seed in range(a.seeds):
            rng = random.Random(f"{name}-{seed}")
            truth = family(name, rng)
            ses = [REL_SE * t for t in truth]
            values = [t + rng.gauss(0, s) for t, s in zip(truth, ses)]
            train, future = values[:N_TRAIN], truth[N_TRAIN:]
            threshold = truth[N_TRAIN - 1] * (1 + rng.uniform(-0.05, 0.4))
            doc = run(a.binary, train, ses[:N_TRAIN], a.model, ["--threshold", repr(threshold)])
            chosen[doc["chosen_model"]] = chosen.get(doc["chosen_model"], 0) + 1
            lo80, hi80 = doc["intervals"]["80"]["lo"], doc["intervals"]["80"]["hi"]
            lo95, hi95 = doc["intervals"]["95"]["lo"], doc["intervals"]["95"]["hi"]
            for k, t in enumerate(future):
                in80 += lo80[k] <= t <= hi80[k]
                in95 += lo95[k] <= t <= hi95[k]
                total += 1
            errors["model"].append(mae(future, doc["forecast"]))
            for b in ("mean", "last", "linear"):
                errors[b].append(mae(future, baseline(b, train, HORIZON)))
            crossed = any(t > threshold for t in future)
            crossing_bins.append((doc["threshold"]["p_exceed"], crossed))
            # Validation: the last 30 of the 90 values held out.
            if name != "flat":
                v = run(a.binary, values, ses, a.model, ["--holdout", str(HORIZON)])["validation"]
                held = truth[N_TRAIN:]
                e = [t - p for t, p in zip(held, v["predicted"])]
                if pstd(held) > 1e-9 * held[0] and v["signal"]["c_ratio"] is not None:
                    c_truth = pstd(e) / pstd(held)
                    c_gaps.append((v["signal"]["c_ratio"], c_truth, v["c_ratio"]))
        mean = {k: sum(v) / len(v) for k, v in errors.items()}
        best = min(("mean", "last", "linear"), key=lambda k: mean[k])
        print(f"{name}: coverage 80 % {100 * in80 / total:.1f} %, 95 % {100 * in95 / total:.1f} % "
              f"of {total} future points; chosen {chosen}")
        print(f"   MAE vs truth: model {mean['model']:.3g}, mean {mean['mean']:.3g}, "
              f"last {mean['last']:.3g}, linear {mean['linear']:.3g}; "
              f"model / best baseline ({best}) {mean['model'] / mean[best]:.3f}")
        if c_gaps:
            k = len(c_gaps)
            gaps = sorted(abs(c - t) for c, t, _ in c_gaps)
            print(f"   C over {k} holdouts: mean against the signal {sum(c for c, _, _ in c_gaps) / k:.3f}, "
                  f"against the truth {sum(t for _, t, _ in c_gaps) / k:.3f}, "
                  f"against the raw values {sum(r for _, _, r in c_gaps) / k:.3f}; "
                  f"|signal - truth| median {gaps[k // 2]:.3f}")
    given = [c for p, c in crossing_bins if 0.7 <= p <= 0.9]
    if given:
        print(f"crossing: of {len(given)} gyros given p_exceed 0.7-0.9, "
              f"{100 * sum(given) / len(given):.0f} % crossed")
    for lo, hi in ((0.0, 0.1), (0.1, 0.3), (0.3, 0.7), (0.9, 1.01)):
        got = [c for p, c in crossing_bins if lo <= p < hi]
        if got:
            print(f"   p_exceed {lo:.1f}-{min(hi, 1):.1f}: {len(got)} gyros, {100 * sum(got) / len(got):.0f} % crossed")


if __name__ == "__main__":
    sys.exit(main())
