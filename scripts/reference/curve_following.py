#!/usr/bin/env python3
"""How closely the whole-run fit follows the measured Allan curve of
simulated gyros with what real ones have beyond the five IEEE 952 terms.

Each regime is an ADIS16405-like MEMS gyro (N 2.4 deg/sqrt(h), B 35 deg/h,
K 90 deg/h/sqrt(h), 2 h at 100 Hz, rate in deg/s), alone or with one
departure: a sinusoid, a first-order low-pass output filter, coarse output
quantization (0.05 deg/s, the ADIS16405's step) or first-order Gauss-Markov
noise. For every curve it prints the figures the issue "Coefficients you
can trust on real gyros" sets bars on, over 0.1-1000 s: the share of taus
where the fitted ADEV lies inside the measured 68.3 % band (bar: >= 60 %)
and the largest |fit / measured - 1| (bar: 25 %), and the fitted N and B
over their truth.

    python3 scripts/reference/curve_following.py --seeds 3
    python3 scripts/reference/curve_following.py --regime lowpass --seeds 5

Needs only a release build (`cargo build --release`); standard library only.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "scripts", "dev"))
from fit_check import check  # noqa: E402

BINARY = os.path.join(ROOT, "target", "release", "gyrocast")
TRUTH = {"N": 2.4, "B": 35.0, "K": 90.0}
REGIMES = {
    "plain": [],
    "sine": ["--sine", "20:30"],
    "lowpass": ["--lowpass-hz", "10"],
    "quantize": ["--quantize", "0.05"],
    "gauss_markov": ["--gauss-markov", "15:20"],
}
TAU_MIN, TAU_MAX = 0.1, 1000.0


def analyse(binary, extra, seed, workdir, analyse_extra=()):
    """Simulates record `seed` with the regime's `extra` arguments and
    returns `gyrocast analyze`'s report (with `analyse_extra` arguments)."""
    path = os.path.join(workdir, f"sim_{seed}.f64")
    common = ["--rate", "100", "--format", "f64le", "--input", "rate", "--unit", "deg/s"]
    sim = [binary, "simulate", "--out", path, "--duration-s", "7200", "--seed", str(7 * seed)]
    sim += common + [f"--{t.lower()}={v}" for t, v in TRUTH.items()] + extra
    subprocess.run(sim, check=True, capture_output=True)
    out = subprocess.run([binary, "analyze", path, "--axes", "3"] + common + list(analyse_extra), check=True,
                         capture_output=True).stdout
    os.remove(path)
    return json.loads(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--regime", action="append", choices=sorted(REGIMES),
                    help="repeatable; default all")
    ap.add_argument("--seeds", type=int, default=3, help="records per regime (3 axes each)")
    ap.add_argument("--binary", default=BINARY, help="gyrocast executable [target/release/gyrocast]")
    a = ap.parse_args()
    print(f"binary {a.binary}; taus {TAU_MIN}-{TAU_MAX} s")
    with tempfile.TemporaryDirectory() as workdir:
        for name in a.regime or list(REGIMES):
            in_band, worst, n_ratio, b_ratio = [], [], [], []
            for seed in range(1, a.seeds + 1):
                report = analyse(a.binary, REGIMES[name], seed, workdir)
                for axis in report["axes"]:
                    c = check(axis, TAU_MIN, TAU_MAX)
                    in_band.append(c["in_band"])
                    worst.append(c["max_rel_dev"])
                    coef = axis["fit"]["coefficients"]
                    if coef.get("N") is not None:
                        n_ratio.append(coef["N"] / TRUTH["N"])
                    if coef.get("B") is not None:
                        b_ratio.append(coef["B"] / TRUTH["B"])
            passing = sum(i >= 0.6 and w <= 0.25 for i, w in zip(in_band, worst))
            print(
                f"{name}: {len(in_band)} curves; in band min {100 * min(in_band):.0f} %, "
                f"median {100 * statistics.median(in_band):.0f} %; worst deviation median "
                f"{100 * statistics.median(worst):.0f} %, max {100 * max(worst):.0f} %; "
                f"both bars met on {passing}; N / true {min(n_ratio):.3f}-{max(n_ratio):.3f}; "
                f"B / true {min(b_ratio):.2f}-{max(b_ratio):.2f} ({len(b_ratio)} resolved)"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
