#!/usr/bin/env python3
"""Forecasts of real per-frame coefficient histories, scored against what
was measured next.

Input: analysis JSONs of real recordings (`gyrocast analyze run.csv ...
--frame-s 20 > run.json`). For every axis, the per-frame series of one
coefficient (frames where it is resolved, with its std_error) is cut at
origins 90 frames apart; the 60 frames before each origin are forecast
30 ahead with `gyrocast forecast` (value,std_error input), and each model
is scored on the 30 measured frames after it:

- mean absolute error relative to the training mean level;
- coverage of the measured values by the 80 % and 95 % intervals widened
  for a measured value: forecast +/- z sqrt(forecast_sd^2 + std_error^2).

The truth is not known on real data, so this checks that a model does not
lose to the naive ones where the sensor is steady and that the intervals
are not too narrow; the per-frame std_error itself comes from the fit.

    python3 scripts/reference/forecast_real.py run1.json ... run6.json --term N

Standard library only; needs target/release/gyrocast.
"""
import argparse
import json
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from forecast_eval import run  # noqa: E402  (the same `gyrocast forecast` call)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BINARY = os.path.join(ROOT, "target", "release", "gyrocast")
Z80, Z95 = 1.281551565545, 1.959963984540
TRAIN, HORIZON, EVERY = 60, 30, 90


def series(doc, term):
    for axis in doc["axes"]:
        frames = [
            f for f in axis["frames"]
            if f["coefficients"].get(term) is not None and f["std_error"].get(term) is not None
        ]
        yield axis["name"], [f["coefficients"][term] for f in frames], [f["std_error"][term] for f in frames]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("analyses", nargs="+")
    ap.add_argument("--term", default="N")
    ap.add_argument("--models", default="auto,classic,mean,linear")
    ap.add_argument("--binary", default=BINARY)
    a = ap.parse_args()
    models = a.models.split(",")
    score = {m: {"mae": 0.0, "forecasts": 0, "in80": 0, "in95": 0, "points": 0} for m in models}
    chosen, scatter = {}, []
    for path in a.analyses:
        with open(path) as f:
            doc = json.load(f)
        for _, v, s in series(doc, a.term):
            if len(v) < TRAIN + HORIZON:
                continue
            d = [y - x for x, y in zip(v, v[1:])]
            scatter.append(math.sqrt(sum(x * x for x in d) / len(d) / 2) / math.sqrt(sum(x * x for x in s) / len(s)))
            for o in range(TRAIN, len(v) - HORIZON + 1, EVERY):
                train, train_se = v[o - TRAIN:o], s[o - TRAIN:o]
                future, future_se = v[o:o + HORIZON], s[o:o + HORIZON]
                level = sum(train) / TRAIN
                for m in models:
                    doc_f = run(a.binary, train, train_se, m, [])
                    if m == "auto":
                        chosen[doc_f["chosen_model"]] = chosen.get(doc_f["chosen_model"], 0) + 1
                    sc = score[m]
                    fc, sd = doc_f["forecast"], doc_f["forecast_sd"]
                    sc["mae"] += sum(abs(p - y) for p, y in zip(fc, future)) / HORIZON / abs(level)
                    sc["forecasts"] += 1
                    for p, y, w, e in zip(fc, future, sd, future_se):
                        width = math.sqrt(w * w + e * e)
                        sc["in80"] += abs(y - p) <= Z80 * width
                        sc["in95"] += abs(y - p) <= Z95 * width
                        sc["points"] += 1
    if not scatter:
        sys.exit(f"no series of {a.term} with {TRAIN + HORIZON} resolved frames")
    print(f"{a.term}: {len(scatter)} series; frame-to-frame scatter / reported std_error "
          f"{min(scatter):.2f}-{max(scatter):.2f}; auto chose {chosen}")
    for m in models:
        sc = score[m]
        print(f"   {m}: {sc['forecasts']} forecasts, MAE / level {sc['mae'] / sc['forecasts']:.4f}, "
              f"measured values inside 80 % {100 * sc['in80'] / sc['points']:.1f} %, "
              f"95 % {100 * sc['in95'] / sc['points']:.1f} %")


if __name__ == "__main__":
    main()
