"""Units at the edges: parsing device quantities and the field-unit factors."""

import math

import pytest

from tfgyro.units import FIELD_UNITS, G, UnitError, from_si, parse_quantity, to_si


def test_temperature_coefficient_is_per_difference_not_per_absolute_kelvin():
    # pint alone reads ppm/degC as ppm per 298.15 K; a coefficient must be per kelvin of difference.
    assert parse_quantity("-60 ppm/degC", "1/K") == pytest.approx(-60e-6, rel=1e-15)
    assert parse_quantity("0.05 mrad/°C", "rad/K") == pytest.approx(5e-5, rel=1e-15)


def test_absolute_temperature():
    assert parse_quantity("25 degC", "K") == pytest.approx(298.15)
    assert parse_quantity("-40 °C", "K") == pytest.approx(233.15)
    assert parse_quantity("300 K", "K") == 300.0


@pytest.mark.parametrize("text, unit, expected", [
    ("15 kHz", "Hz", 15e3),
    ("10 um", "m", 1e-5),
    ("2 µm", "m", 2e-6),
    ("20 deg/s", "rad/s", math.radians(20)),
    ("50 deg/h", "rad/s", math.radians(50) / 3600),
    ("0.3 deg/sqrt(h)", "rad/s**0.5", math.radians(0.3) / 60),
    ("1 deg/h/sqrt(h)", "rad/s**1.5", math.radians(1) / 3600 / 60),
    ("2.0e-15 kg*m^2", "kg*m**2", 2e-15),
])
def test_parse_quantities(text, unit, expected):
    assert parse_quantity(text, unit) == pytest.approx(expected, rel=1e-14)


def test_decimal_inputs_stay_exact():
    assert parse_quantity("10 um", "m") == 1e-5
    assert parse_quantity("400 um", "m") == 4e-4


def test_bare_number_needs_a_unit_unless_dimensionless():
    assert parse_quantity(5e4, "1") == 5e4
    with pytest.raises(UnitError, match="has no unit"):
        parse_quantity(5e-9, "kg")
    with pytest.raises(UnitError, match="has no unit"):
        parse_quantity("5e-9", "kg")


def test_wrong_dimension_and_unknown_unit():
    with pytest.raises(UnitError, match="not a quantity of the kind"):
        parse_quantity("5 m", "kg")
    with pytest.raises(UnitError, match="cannot read"):
        parse_quantity("5 furlongs_per_fortnightx", "m/s")


def test_field_unit_factors_agree_with_pint():
    import pint

    ureg = pint.UnitRegistry()
    checks = {
        "deg/h": "degree/hour",
        "deg/h/g": "degree/hour/(9.80665 m/s**2)",
        "deg/h/g^2": "degree/hour/(9.80665 m/s**2)**2",
        "ppm/g": "ppm/(9.80665 m/s**2)",
        "ppm/(deg/s)^2": "ppm/(degree/s)**2",
        "deg/sqrt(h)": "degree/hour**0.5",
        "deg/h/sqrt(h)": "degree/hour**1.5",
        "mV/(deg/s)": "mV/(degree/s)",
        "deg/h/(degC/min)": "degree/hour/(kelvin/minute)",
    }
    for field, spelled in checks.items():
        si = ureg.parse_expression(spelled).to_base_units().magnitude
        assert FIELD_UNITS[field] == pytest.approx(si, rel=1e-12), field


def test_round_trip():
    assert from_si(to_si(3.5, "deg/h/g"), "deg/h/g") == pytest.approx(3.5)
    assert to_si(1.0, "g") == G
