#!/usr/bin/env python3
"""Reference fixtures for `gyrocast analyze --deviation` from allantools 2024.6.

Writes tests/fixtures/allan/deviations.json (run from the crate root):

    pip install allantools==2024.6
    python3 scripts/reference/deviation_fixtures.py

The series come from the generator documented in allan_fixtures.py (the
Rust test regenerates them bit for bit); a "ramp" case adds slope * i to the
white series, the rate drift that the Hadamard deviations remove. For every
case the file holds each deviation as allantools returns it (taus, values,
term counts), and for a grid of (alpha, m, N) the EDF allantools gives each
deviation's bounds: ci.edf_greenhall with that deviation's d, overlap and
modification, and ci.edf_totdev.
"""
import json
import os
import sys

import allantools
import allantools.ci as ci
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from allan_fixtures import averaging_factors, generate  # noqa: E402

CASES = [
    # name, kind, seed, n, slope, data_type, tau0, spec
    ("white_rate_octave", "white", 11, 4000, 0.0, "freq", 1.0, "octave"),
    ("flicker_rate_log5", "flicker", 12, 3000, 0.0, "freq", 0.01, "log:5"),
    ("walk_rate_decade", "walk", 13, 3000, 0.0, "freq", 0.002, "decade"),
    ("ramp_rate_log10", "white", 14, 3000, 1.0e-3, "freq", 0.1, "log:10"),
    ("white_phase_octave", "white", 15, 2001, 0.0, "phase", 1.0, "octave"),
]

DEVIATIONS = ["oadev", "mdev", "hdev", "ohdev", "tdev", "totdev"]

# d, overlapping, modified of each deviation's Greenhall EDF.
GREENHALL = {
    "oadev": (2, True, False),
    "mdev": (2, True, True),
    "tdev": (2, True, True),
    "hdev": (3, False, False),
    "ohdev": (3, True, False),
}


def main():
    cases = []
    for name, kind, seed, n, slope, data_type, tau0, spec in CASES:
        data = np.array(generate(kind, seed, n, 0.0))
        data = data + slope * np.arange(n, dtype=float)
        n_phase = n + 1 if data_type == "freq" else n
        ms = averaging_factors(spec, n_phase, tau0)
        taus = np.array(ms, dtype=float) * tau0
        case = {
            "name": name, "kind": kind, "seed": seed, "n": n, "slope": slope,
            "data_type": data_type, "tau0_s": tau0, "spec": spec,
            "check_sum": float(np.sum(data)),
        }
        for dev in DEVIATIONS:
            t, d, _, ns = getattr(allantools, dev)(
                data, rate=1.0 / tau0, data_type=data_type, taus=taus)
            case[dev] = {"tau_s": t.tolist(), "dev": d.tolist(),
                         "n": ns.astype(int).tolist()}
        cases.append(case)

    edf = []
    for dev in DEVIATIONS:
        for alpha in (2, 1, 0, -1, -2):
            for n_phase in (1001, 20001, 930001):
                for m in (1, 3, 10, 64, 250):
                    if n_phase < 4 * m + 1:
                        continue
                    if dev == "totdev":
                        v = ci.edf_totdev(n_phase, m, alpha)
                    else:
                        d, overlapping, modified = GREENHALL[dev]
                        try:
                            v = ci.edf_greenhall(
                                alpha=alpha, d=d, m=m, N=n_phase,
                                overlapping=overlapping, modified=modified)
                        except NotImplementedError:
                            # allantools leaves some (alpha, d) cases out.
                            continue
                    edf.append({"deviation": dev, "alpha": alpha, "m": m,
                                "n_phase": n_phase, "edf": float(v)})

    out = {"generator": "allantools " + allantools.__version__,
           "cases": cases, "edf": edf}
    path = os.path.join("tests", "fixtures", "allan", "deviations.json")
    with open(path, "w") as f:
        json.dump(out, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
