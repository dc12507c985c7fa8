"""Independent symbolic derivations (sympy) of the paper's equations, against the code."""

import pytest
import sympy as sp

from tfgyro import physics

m, w, l0, F0, J, kx, ky, Dx, Dy, kc, ku, Om = sp.symbols("m omega l0 F0 J k_x k_y D_x D_y k_c k_u Omega", positive=True)
a, b, dT = sp.symbols("alpha beta DeltaT", real=True)


def test_corrected_eq4_follows_from_eq3():
    Qx, Qy = sp.sqrt(m * kx) / Dx, sp.sqrt(J * ky) / Dy
    theta = 4 * m * w * Om * l0 * F0 * Qx * Qy / (kx * ky)  # eq. (3), amplitude
    S = sp.simplify(kc * ku * theta / Om)
    corrected = 4 * m**sp.Rational(3, 2) * w * l0 * F0 * sp.sqrt(J) * kc * ku / (Dx * Dy * sp.sqrt(kx * ky))
    printed = 4 * m * w * l0 * F0 * sp.sqrt(m * J * kc * ku) / sp.sqrt(kx * ky * Dx * Dy)
    assert sp.simplify(S - corrected) == 0
    assert sp.simplify(S - printed) != 0


def _matched_sensitivity(drive):
    """S(ΔT)/S(0) for matched modes, substituting eqs. (14), (17), (19), (21) (D_x, D_y fixed)."""
    kx0, kt0, J0, kc0, X0 = sp.symbols("k_x0 k_theta0 J_0 k_c0 X_0", positive=True)
    kx_T = kx0 * (1 + a * dT) * (1 + b * dT)
    kt_T = kt0 * (1 + a * dT) * (1 + b * dT) ** 3
    J_T = J0 * (1 + b * dT) ** 2
    kc_T = kc0 * (1 + b * dT)
    w0 = sp.sqrt(kx0 / m)
    if drive == "open-loop-formula":  # the paper's reading: matched formula (4) with ω and F0 fixed
        S = 4 * m**sp.Rational(3, 2) * w0 * l0 * F0 * sp.sqrt(J_T) * kc_T / (Dx * Dy * sp.sqrt(kx_T * kt_T))
    else:
        wT = sp.sqrt(kx_T / m)  # the PLL holds ω at the drive resonance, which stays matched
        X = F0 / (Dx * wT) if drive == "pll" else X0
        S = kc_T * 4 * m * l0 * wT * X / (Dy * wT)  # |H| = 1/(D_y ω) at the sense resonance
    return sp.simplify(S / S.subs(dT, 0))


@pytest.mark.parametrize("drive, expected", [
    ("pll", sp.sqrt((1 + b * dT) / (1 + a * dT))),        # the temperature factor of eq. (23)
    ("pll-agc", 1 + b * dT),
    ("open-loop-formula", 1 / (1 + a * dT)),
])
def test_temperature_factor_of_each_drive_case(drive, expected):
    ratio = _matched_sensitivity(drive)
    values = {a: sp.Rational(-60, 10**6), b: sp.Rational(26, 10**7), dT: 37}
    assert float(ratio.subs(values)) == pytest.approx(float(expected.subs(values)), rel=1e-14)


@pytest.mark.parametrize("drive", ["pll", "pll-agc"])
def test_code_matches_exact_matched_temperature_factor(matched_device, drive):
    d = matched_device
    expected = _matched_sensitivity(drive).subs(
        {a: d.modulus_temperature_coefficient, b: d.expansion_coefficient})
    for delta in (-60.0, 30.0, 55.0):
        code = physics.sensitivity(d, delta, drive=drive) / physics.sensitivity(d, 0.0, drive=drive)
        assert code == pytest.approx(float(expected.subs(dT, delta)), rel=1e-12)


def test_lambda_fz_from_taylor_expansion_of_gap(default_device):
    z0, mres, kz, fz = sp.symbols("z_0 m_res k_z f_z", positive=True)
    k_c = 1 / (z0 - mres * fz / kz) ** 3  # eq. (20): k_c ∝ 1/z0³ with the gap shifted by Δz
    first = sp.series(k_c * z0**3, fz, 0, 2).removeO().coeff(fz)
    assert sp.simplify(first - 3 * mres / (z0 * kz)) == 0
    d = default_device
    value = float(first.subs({z0: d.sense_gap, mres: d.resonator_mass, kz: d.suspension_stiffness_z}))
    assert d.lambda_fz == pytest.approx(value, rel=1e-14)


def test_lambda_rate_from_centrifugal_deflection(default_device):
    Jf = sp.symbols("J_f", positive=True)
    inertia = Jf + 2 * m * (l0 + m * l0 * Om**2 / kx) ** 2
    s = sp.symbols("s", positive=True)  # s = Ω²
    slope = sp.diff(inertia.subs(Om, sp.sqrt(s)), s).subs(s, 0)
    assert sp.simplify(slope - 4 * m**2 * l0**2 / kx) == 0
    d = default_device
    value = float(slope.subs({m: d.proof_mass, l0: d.lever_arm, kx: d.drive_stiffness0}))
    assert d.lambda_rate(0.0) == pytest.approx(value, rel=1e-14)
    # the paper's λ_ω1 with Σ over one half is half of it (docs/physics.md)
    assert physics.lambda_rate_paper(d) == pytest.approx(value / 2, rel=1e-14)
