#!/usr/bin/env python3
"""How often the printed 68.3 % band of the whole-run Allan curve holds the
true ADEV, tau by tau, on simulated gyros whose true curve is known.

The records are curve_following.py's plain regime (ADIS16405-like MEMS
gyros: N 2.4 deg/sqrt(h), B 35 deg/h, K 90 deg/h/sqrt(h), 2 h at 100 Hz,
three axes each). The true curve is IEEE Std 952's
sigma^2 = N^2/tau + (2 ln2/pi) B^2 + K^2 tau/3 (deg/h, s). For each tau it
prints the share of curves whose band holds the truth (68.3 % when the
band is honest; with K curves its own standard error is about
sqrt(0.68 * 0.32 / K)), the noise types (alpha) the bands were given and
the range of their EDFs. These are the figures behind the issue's item
"plausible bands at long tau".

    python3 scripts/reference/band_coverage.py --seeds 10
    python3 scripts/reference/band_coverage.py --seeds 10 --noise-types data

Needs only a release build (`cargo build --release`); standard library only.
"""
import argparse
import collections
import math
import os
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from curve_following import BINARY, TRUTH, analyse  # noqa: E402


def true_adev(tau):
    n, b, k = TRUTH["N"] * 60.0, TRUTH["B"], TRUTH["K"] / 60.0
    return math.sqrt(n * n / tau + 2.0 * math.log(2.0) / math.pi * b * b + k * k * tau / 3.0)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="records (3 axes each)")
    ap.add_argument("--tau-min", type=float, default=10.0, help="shortest tau printed, s")
    ap.add_argument("--noise-types", choices=["model", "data"], default="model")
    ap.add_argument("--binary", default=BINARY, help="gyrocast executable [target/release/gyrocast]")
    a = ap.parse_args()
    held = collections.defaultdict(list)
    alphas = collections.defaultdict(collections.Counter)
    edfs = collections.defaultdict(list)
    extra = ["--noise-types", a.noise_types]
    with tempfile.TemporaryDirectory() as workdir:
        for seed in range(1, a.seeds + 1):
            report = analyse(a.binary, [], seed, workdir, analyse_extra=extra)
            for axis in report["axes"]:
                c = axis["allan"]
                for i, tau in enumerate(c["tau_s"]):
                    lo, hi = c["adev_lo"][i], c["adev_hi"][i]
                    if tau < a.tau_min or lo is None or hi is None:
                        continue
                    key = round(tau, 2)
                    held[key].append(lo <= true_adev(tau) <= hi)
                    alphas[key][c["alpha"][i]] += 1
                    edfs[key].append(c["edf"][i])
    print(f"binary {a.binary}; noise types {a.noise_types}; {a.seeds} records x 3 axes")
    print("   tau (s)  truth in band  alpha: curves        EDF")
    for key in sorted(held):
        share = 100.0 * sum(held[key]) / len(held[key])
        types = ", ".join(f"{k}: {v}" for k, v in sorted(alphas[key].items()))
        print(f"{key:10.2f}  {share:9.1f} %   {types:20s} {min(edfs[key]):.1f}-{max(edfs[key]):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
