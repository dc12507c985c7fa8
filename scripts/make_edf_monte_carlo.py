"""Simulate the degrees of freedom of the total deviations and Theo1, for tests/data/edf_monte_carlo.csv.

    .venv/bin/python scripts/make_edf_monte_carlo.py      (about 2 minutes on two cores)

The edf of a variance estimate is 2 E[σ̂²]² / Var[σ̂²]. Here it is measured on 4000 records of 1001
phase points of white PM (α = 2), white FM (α = 0) and random-walk FM (α = −2), each generated from
seeded Gaussian samples (white PM: the phase itself; white FM: its running sum; random-walk FM: the
running sum twice), for the factors the published edf forms are fitted over. The standard error of
each edf is from the sample kurtosis of the estimates: SE/edf = √((κ − 1)/R). tests/test_allan_family.py
holds the edf forms of `tfgyro.allan.edf` against this table.
"""

from pathlib import Path

import numpy as np

from tfgyro.allan.total import extended_variance

POINTS = 1001
RECORDS = 4000
SEED = 20261217
CASES = {"mtotdev": (1, 2, 4, 16, 64), "htotdev": (1, 2, 4, 16, 64), "theo1": (10, 100, 400)}
ALPHAS = (2, 0, -2)


def record(rng: np.random.Generator, alpha: int) -> np.ndarray:
    """One record of phase of power-law noise α (2, 0 or −2)."""
    if alpha == 2:
        return rng.standard_normal(POINTS)
    y = rng.standard_normal(POINTS - 1)
    if alpha == -2:
        y = np.cumsum(y)
    return np.concatenate([[0.0], np.cumsum(y)])


def main() -> None:
    rows = ["kind,alpha,m,points,records,edf,se"]
    for alpha in ALPHAS:
        rng = np.random.default_rng([SEED, alpha + 2])
        kinds = [k for k in CASES if not (k == "htotdev" and alpha == 2)]
        values = {(k, m): np.empty(RECORDS) for k in kinds for m in CASES[k]}
        for r in range(RECORDS):
            x = record(rng, alpha)
            for k, m in values:
                values[k, m][r] = extended_variance(k, x, m, 1.0)[0]
        for (k, m), v in values.items():
            mean, var = v.mean(), v.var(ddof=1)
            kurtosis = np.mean((v - mean) ** 4) / np.mean((v - mean) ** 2) ** 2
            edf = 2.0 * mean**2 / var
            rows.append(f"{k},{alpha},{m},{POINTS},{RECORDS},{edf:.2f},{edf * np.sqrt((kurtosis - 1) / RECORDS):.2f}")
    out = Path(__file__).resolve().parent.parent / "tests" / "data" / "edf_monte_carlo.csv"
    out.write_text("\n".join(rows) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
