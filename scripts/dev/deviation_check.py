#!/usr/bin/env python3
"""`gyrocast analyze --deviation` against allantools on any CSV recording.

For each deviation (oadev, mdev, hdev, ohdev, tdev, totdev), runs
`gyrocast analyze FILE --deviation D --json` and allantools on the same
samples at the same taus, checks that both keep the same taus with the same
term counts, and prints the largest relative difference over all axes. Use
it on real recordings that cannot be committed (their licence), as the
fixture test (tests/allan_allantools.rs) uses generated series.

    pip install allantools==2024.6 numpy
    python3 scripts/dev/deviation_check.py rec.csv --rate 100 --unit deg/s

The CSV holds a header row and one column per axis (no time column); the
unit is deg/s or deg/h of rate. GYROCAST names the binary (default
target/release/gyrocast).
"""
import argparse
import json
import os
import subprocess

import allantools
import numpy as np

TO_DEG_PER_H = {"deg/s": 3600.0, "deg/h": 1.0}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("csv")
    ap.add_argument("--rate", type=float, required=True, help="Hz")
    ap.add_argument("--unit", choices=sorted(TO_DEG_PER_H), default="deg/s")
    ap.add_argument("--taus", default="octave")
    args = ap.parse_args()
    binary = os.environ.get("GYROCAST", "target/release/gyrocast")
    data = np.loadtxt(args.csv, delimiter=",", skiprows=1, ndmin=2)
    data = data * TO_DEG_PER_H[args.unit]
    for dev in ["oadev", "mdev", "hdev", "ohdev", "tdev", "totdev"]:
        out = subprocess.run(
            [binary, "analyze", args.csv, "--rate", str(args.rate),
             "--input", "rate", "--unit", args.unit, "--deviation", dev,
             "--taus", args.taus, "--json"],
            capture_output=True, check=True).stdout
        report = json.loads(out)
        worst = 0.0
        for ax, axis in enumerate(report["axes"]):
            ours = axis["deviation"]
            taus = np.array(ours["tau_s"])
            t, ref, _, n = getattr(allantools, dev)(
                data[:, ax], rate=args.rate, data_type="freq", taus=taus)
            if len(t) != len(taus) or list(n.astype(int)) != ours["n_terms"]:
                raise SystemExit(f"{dev} axis {axis['name']}: other taus or term counts")
            rel = np.abs(np.array(ours["dev"]) - ref) / np.abs(ref)
            worst = max(worst, float(np.max(rel)))
        print(f"{dev}: {len(taus)} taus x {len(report['axes'])} axes ({ours['unit']}), "
              f"largest relative difference {worst:.2e}")


if __name__ == "__main__":
    main()
