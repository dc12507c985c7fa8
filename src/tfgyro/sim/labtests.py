"""Profiles of the standard lab tests of a gyro (IEEE Std 1431 test procedures, in outline).

Each generator returns a `Profile`; arguments are in field units (deg/s, °C, g, s).
- `rate_table`: scale-factor sweep, each rate clockwise and counter-clockwise;
- `tumble`: static positions about a horizontal axis, Earth rate and gravity in the gyro frame;
- `thermal_soak`, `thermal_ramp`: temperature plateaus, and a linear ramp between them;
- `centrifuge`: specific force above 1 g;
- `static`: a long run at rest.
Re-orientation between positions is not simulated: each position starts at once, and its first
``settle`` seconds are meant to be discarded by the analysis (they are named ``settle``).

Tumble geometry. The gyro starts with Z up and its Y (input) axis at ``heading`` (degrees east of
north), so X = Y × Z is horizontal. Position k rotates it by 360°·k/n about its own ``axis``. At
rest the specific force is +1 g up; Earth rate is 15.041 °/h about the local north-and-up direction
(latitude φ: cos φ north, sin φ up). Both are expressed in the gyro frame.
"""

from __future__ import annotations

from ..exceptions import TfgyroError, check_number
from ..geometry import earth_rate_enu, tumble_inputs, tumble_orientations
from ..profile import Profile, Segment, build_profile
from ..units import ZERO_CELSIUS


def tumble(positions: int = 8, axis: str = "y", latitude_deg: float = 45.0, heading_deg: float = 0.0,
           dwell: float = 60.0, settle: float = 1.0, temperature_c: float = 25.0, angles_deg=None) -> Profile:
    """Multi-position tumble. ``positions`` equally spaced (or ``angles_deg``); 8 about y gives 45° steps."""
    if axis not in ("x", "y", "z"):
        raise TfgyroError(f"the tumble axis must be x, y or z, not {axis!r}", parameter="axis")
    if angles_deg is None:
        check_number(positions, "the number of tumble positions", "positions", low=1.0)
    _times(dwell=dwell, settle=settle)
    _place(latitude_deg, heading_deg)
    _temperatures([temperature_c], "temperature_c")
    segments = []
    for k, rot in enumerate(tumble_orientations(positions, axis, heading_deg, angles_deg)):
        rate, force = tumble_inputs(rot, latitude_deg)
        name = f"position {k + 1}"
        segments.append(Segment(settle, rate, tuple(force), temperature_c, name=f"{name} settle"))
        segments.append(Segment(dwell, rate, tuple(force), temperature_c, name=name))
    return build_profile(segments, temperature_c, source="tumble", test="tumble")


def rate_table(rates_dps=(1.0, 10.0, 50.0, 100.0, 200.0, 300.0), dwell: float = 10.0, settle: float = 0.5,
               temperature_c: float = 25.0, both_directions: bool = True,
               specific_force=(0.0, 0.0, 1.0)) -> Profile:
    """Rate-table sweep: rest, then each rate (CW and CCW), input axis along the table axis."""
    _times(dwell=dwell, settle=settle)
    _temperatures([temperature_c], "temperature_c")
    for rate in rates_dps:
        check_number(rate, "a rate of the table", "rates_dps", unit="deg/s")
    segments = [Segment(dwell, 0.0, tuple(specific_force), temperature_c, name="rest")]
    for rate in rates_dps:
        for sign in ((1.0, -1.0) if both_directions else (1.0,)):
            name = f"{sign * rate:+g} deg/s"
            segments.append(Segment(settle, sign * rate, name=f"{name} settle"))
            segments.append(Segment(dwell, sign * rate, name=name))
    return build_profile(segments, temperature_c, source="rate table", test="rate_table")


def thermal_soak(temperatures_c=(-40.0, 25.0, 85.0), dwell: float = 60.0, rate_dps: float = 0.0) -> Profile:
    """Temperature plateaus (the chamber's own ramp between them is not simulated)."""
    _times(dwell=dwell)
    _temperatures(temperatures_c, "temperatures_c")
    check_number(rate_dps, "the rate", "rate_dps", unit="deg/s")
    segments = [Segment(dwell, rate_dps, (0.0, 0.0, 1.0), t, name=f"soak {t:g} °C") for t in temperatures_c]
    return build_profile(segments, temperatures_c[0], source="thermal soak", test="thermal_soak")


def thermal_ramp(start_c: float = -40.0, end_c: float = 85.0, ramp_c_per_min: float = 1.0,
                 hold: float = 60.0, rate_dps: float = 0.0) -> Profile:
    """Hold at ``start_c``, ramp linearly to ``end_c`` at ``ramp_c_per_min``, hold again."""
    check_number(ramp_c_per_min, "the thermal ramp rate", "ramp_c_per_min", low=0.0, low_open=True, unit="°C/min")
    _temperatures([start_c], "start_c")
    _temperatures([end_c], "end_c")
    _times(hold=hold)
    check_number(rate_dps, "the rate", "rate_dps", unit="deg/s")
    duration = abs(end_c - start_c) / ramp_c_per_min * 60.0
    segments = [Segment(hold, rate_dps, (0.0, 0.0, 1.0), start_c, name="hold start"),
                Segment(duration, rate_dps, (0.0, 0.0, 1.0), end_c, ramp=True, name="ramp"),
                Segment(hold, rate_dps, (0.0, 0.0, 1.0), end_c, name="hold end")]
    return build_profile(segments, start_c, source="thermal ramp", test="thermal_ramp")


def centrifuge(levels_g=(2.0, 4.0, 6.0), axis: str = "x", dwell: float = 30.0, settle: float = 1.0,
               temperature_c: float = 25.0) -> Profile:
    """Centrifuge: gyro Z up, centripetal specific force along ±``axis`` (x or z offsets add to gravity).

    ``levels_g`` are the centripetal levels; with axis x the gyro sees (±a, 0, 1) g, so |f| > 1 g and
    f_x·f_z ≠ 0. The arm turns about the vertical (gyro Z), so the input axis Y sees no arm rate.
    """
    if axis not in ("x", "z"):
        raise TfgyroError("centrifuge axis must be x or z", parameter="axis")
    _times(dwell=dwell, settle=settle)
    _temperatures([temperature_c], "temperature_c")
    for level in levels_g:
        check_number(level, "a centripetal level", "levels_g", low=0.0, unit="g")
    segments = [Segment(dwell, 0.0, (0.0, 0.0, 1.0), temperature_c, name="rest")]
    for level in levels_g:
        for sign in (1.0, -1.0):
            force = (sign * level, 0.0, 1.0) if axis == "x" else (0.0, 0.0, 1.0 + sign * level)
            name = f"{sign * level:+g} g along {axis}"
            segments.append(Segment(settle, 0.0, force, name=f"{name} settle"))
            segments.append(Segment(dwell, 0.0, force, name=name))
    return build_profile(segments, temperature_c, source="centrifuge", test="centrifuge")


def static(duration: float = 3600.0, temperature_c: float = 25.0, latitude_deg: float | None = None) -> Profile:
    """At rest, Z up, input axis north (Earth rate included when a latitude is given)."""
    _times(duration=duration)
    _temperatures([temperature_c], "temperature_c")
    if latitude_deg is not None:
        _place(latitude_deg, 0.0)
    rate = 0.0 if latitude_deg is None else float(earth_rate_enu(latitude_deg)[1])
    return build_profile([Segment(duration, rate, (0.0, 0.0, 1.0), temperature_c, name="static")],
                         temperature_c, source="static", test="static")


def _times(**seconds: float) -> None:
    """Each duration a finite number of seconds > 0, or a `TfgyroError` naming it."""
    for name, value in seconds.items():
        check_number(value, f"the {name}", name, low=0.0, low_open=True, unit="s")


def _temperatures(values, parameter: str) -> None:
    for value in values:
        check_number(value, "a temperature", parameter, low=-ZERO_CELSIUS, unit="°C")


def _place(latitude_deg: float, heading_deg: float) -> None:
    check_number(latitude_deg, "the latitude", "latitude_deg", low=-90.0, high=90.0, unit="deg")
    check_number(heading_deg, "the heading", "heading_deg", unit="deg")
