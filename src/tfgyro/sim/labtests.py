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

from ..errors import TfgyroError
from ..geometry import earth_rate_enu, tumble_inputs, tumble_orientations
from .profile import Profile, Segment, build_profile


def tumble(positions: int = 8, axis: str = "y", latitude_deg: float = 45.0, heading_deg: float = 0.0,
           dwell: float = 60.0, settle: float = 1.0, temperature_c: float = 25.0, angles_deg=None) -> Profile:
    """Multi-position tumble. ``positions`` equally spaced (or ``angles_deg``); 8 about y gives 45° steps."""
    if positions < 1 and angles_deg is None:
        raise TfgyroError("a tumble needs at least one position", parameter="positions")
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
    segments = [Segment(dwell, 0.0, tuple(specific_force), temperature_c, name="rest")]
    for rate in rates_dps:
        for sign in ((1.0, -1.0) if both_directions else (1.0,)):
            name = f"{sign * rate:+g} deg/s"
            segments.append(Segment(settle, sign * rate, name=f"{name} settle"))
            segments.append(Segment(dwell, sign * rate, name=name))
    return build_profile(segments, temperature_c, source="rate table", test="rate_table")


def thermal_soak(temperatures_c=(-40.0, 25.0, 85.0), dwell: float = 60.0, rate_dps: float = 0.0) -> Profile:
    """Temperature plateaus (the chamber's own ramp between them is not simulated)."""
    segments = [Segment(dwell, rate_dps, (0.0, 0.0, 1.0), t, name=f"soak {t:g} °C") for t in temperatures_c]
    return build_profile(segments, temperatures_c[0], source="thermal soak", test="thermal_soak")


def thermal_ramp(start_c: float = -40.0, end_c: float = 85.0, ramp_c_per_min: float = 1.0,
                 hold: float = 60.0, rate_dps: float = 0.0) -> Profile:
    """Hold at ``start_c``, ramp linearly to ``end_c`` at ``ramp_c_per_min``, hold again."""
    if ramp_c_per_min <= 0:
        raise TfgyroError("thermal ramp rate must be > 0 °C/min", parameter="ramp_c_per_min")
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
    rate = 0.0 if latitude_deg is None else float(earth_rate_enu(latitude_deg)[1])
    return build_profile([Segment(duration, rate, (0.0, 0.0, 1.0), temperature_c, name="static")],
                         temperature_c, source="static", test="static")
