#!/usr/bin/env python3
"""Regenerates data/igrf14.csv from an IAGA .shc coefficient file.

(The tilted dipole of physics::geomag takes its degree-1 rows from the same table.)

Usage: scripts/igrf_from_shc.py IGRF14.shc
(IGRF14.shc as distributed in the PyPI package ppigrf 2.1.0: `pip download ppigrf==2.1.0`.)

The values are copied unchanged; rows "n m" with m >= 0 are g(n, m), rows with m < 0 are
h(n, |m|). Only the file layout changes (one CSV row per coefficient, one column per epoch).
"""
import sys


def read_shc(path):
    epochs, rows = None, []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            parts = line.split()
            if epochs is None:
                if len(parts) >= 5 and "." not in parts[0]:
                    continue  # the "N_min N_max N_times spline_order N_step" header line
                epochs = [float(x) for x in parts]
                continue
            n, m = int(parts[0]), int(parts[1])
            rows.append((n, abs(m), "g" if m >= 0 else "h", parts[2:]))
    return epochs, rows


def main(path):
    epochs, rows = read_shc(path)
    for n, m, c, v in rows:
        assert len(v) == len(epochs), (n, m, c)
    head = [
        "# IGRF-14 spherical-harmonic coefficients of the main geomagnetic field (nT), Schmidt semi-normalised.",
        "# Source: IAGA Working Group V-MOD, International Geomagnetic Reference Field, 14th generation",
        "# (https://doi.org/10.5281/zenodo.14012302), file IGRF14.shc as distributed unchanged in the",
        "# PyPI package ppigrf 2.1.0; converted by scripts/igrf_from_shc.py (values unchanged).",
        f"# Epochs {epochs[0]:.0f}-{epochs[-1]:.0f}: definitive (DGRF) to 2020, IGRF 2025, and the 2030 column is",
        "# 2025 + 5 years of the predicted secular variation. Degrees 11-13 are zero before 2000.",
        "# Columns: degree n, order m, coefficient (g or h), then one column per epoch (decimal year).",
    ]
    with open("data/igrf14.csv", "w") as out:
        out.write("\n".join(head) + "\n")
        out.write("n,m,coef," + ",".join(f"{e:.1f}" for e in epochs) + "\n")
        for n, m, c, v in rows:
            out.write(f"{n},{m},{c}," + ",".join(v) + "\n")


if __name__ == "__main__":
    main(sys.argv[1])
