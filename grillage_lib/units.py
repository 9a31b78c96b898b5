"""Unit parsing at the file boundary.

Every dimensional input is a string with its unit (``"92 ft"``, ``"29000 ksi"``); it is parsed
with pint and converted to the library's internal SI base units (m, kg, s, N, Pa, rad). Inside
the library every number is SI; conversion back to US customary happens only at the output
boundary (:func:`to_us`).
"""
from __future__ import annotations

import math

import pint

ureg = pint.UnitRegistry()
ureg.define("kip = 1000 * lbf")
ureg.define("psf = lbf / ft**2")
ureg.define("plf = lbf / ft")
ureg.define("microstrain = 1e-6 = ue")
ureg.define("percent_ratio = 0.01 = pct")
Q_ = ureg.Quantity


class InputError(ValueError):
    """A user input that cannot be used: names the file, the field and what was expected.

    Parameters
    ----------
    file : str or None
        The file the input came from (None: given in code).
    field : str
        The field, dotted as in the file (``"girders[2].I"``).
    expected : str
        What the field must hold, in words.
    got : object, optional
        The value given.
    """

    def __init__(self, file: str | None, field: str, expected: str, got=None):
        self.file = file
        self.field = field
        self.expected = expected
        self.got = got
        where = f"{file}: " if file else ""
        got_txt = f" (got {got!r})" if got is not None else ""
        super().__init__(f"{where}field '{field}': expected {expected}{got_txt}")


# unit families: name -> (pint dimensionality example, SI unit the value is returned in, example)
FAMILIES = {
    "length": ("m", "a length such as \"92 ft\" or \"25 m\""),
    "area": ("m**2", "an area such as \"50 in^2\""),
    "inertia": ("m**4", "a second moment of area such as \"2.9 m^4\" or \"60000 in^4\""),
    "modulus": ("Pa", "a modulus or stress such as \"29000 ksi\" or \"200 GPa\""),
    "mass_per_length": ("kg/m", "a mass per length such as \"2303 kg/m\" or \"0.1 kip*s^2/in^2\""),
    "polar_mass": ("kg*m", "a mass moment of inertia per length such as \"500 kg*m^2/m\""),
    "density": ("kg/m**3", "a mass density such as \"150 lb/ft^3\" or \"2400 kg/m^3\""),
    "force": ("N", "a force such as \"8 kip\" or \"35 kN\""),
    "mass": ("kg", "a mass such as \"3000 kg\" or \"10 kip*s^2/in\""),
    "stiffness": ("N/m", "a stiffness such as \"5000 kip/in\" or \"1e6 N/m\""),
    "damping": ("N*s/m", "a damping coefficient such as \"10 kip*s/in\""),
    "rot_stiffness": ("N*m", "a rotational stiffness such as \"1e6 kip*in/rad\""),
    "mass_inertia": ("kg*m**2", "a mass moment of inertia such as \"1e5 kg*m^2\""),
    "speed": ("m/s", "a speed such as \"60 mph\" or \"100 km/h\""),
    "angle": ("rad", "an angle such as \"30 deg\""),
    "ratio": ("", "a ratio such as \"2 %\" or \"0.02\""),
    "time": ("s", "a time such as \"0.001 s\""),
    "frequency": ("Hz", "a frequency such as \"3 Hz\""),
    "pressure": ("Pa", "a pressure such as \"25 psf\""),
    "force_per_length": ("N/m", "a force per length such as \"0.64 kip/ft\""),
}


def _normalise(text: str) -> str:
    t = text.strip().replace("^", "**")
    t = t.replace("%", " percent")
    # lb/ft^3 as a density reads as pound-mass; psf / plf are forces per area/length
    return t


def parse_quantity(value, family: str, *, file: str | None = None, field: str = "?",
                   positive: bool = False, nonnegative: bool = False) -> float:
    """Parse ``value`` (a string with unit) into SI base units of ``family`` and return a float.

    Raises :class:`InputError` naming ``file`` and ``field`` for a bare number, a unit of the
    wrong family, an unparsable string, or a sign the field does not allow.

    Parameters
    ----------
    value : str
        A number with its unit, e.g. ``"92 ft"`` (``%`` for ratios).
    family : str
        The unit family (a key of :data:`FAMILIES`, e.g. ``"length"``).
    file : str, optional
        The file named in an error.
    field : str, optional
        The field named in an error.
    positive, nonnegative : bool, optional
        Require a value > 0 or >= 0.

    Returns
    -------
    float
        The value in the family's SI unit (m, Pa, kg/m, ...).
    """
    si_unit, example = FAMILIES[family]
    if isinstance(value, bool) or value is None:
        raise InputError(file, field, example, value)
    if isinstance(value, (int, float)):
        if family == "ratio":
            q = Q_(float(value), "")
        else:
            raise InputError(file, field, f"{example}: a bare number has no unit", value)
    elif isinstance(value, str):
        try:
            q = ureg.Quantity(_normalise(value))
        except Exception:
            raise InputError(file, field, example, value) from None
        if not isinstance(q, pint.Quantity):  # a plain number inside a string
            q = Q_(float(q), "")
        bare = str(q.units) in ("", "dimensionless")
        if family == "angle" and bare or family not in ("ratio", "angle") and q.dimensionless:
            raise InputError(file, field, f"{example}: a bare number has no unit", value)
    else:
        raise InputError(file, field, example, value)
    try:
        mag = float(q.to(si_unit).magnitude) if si_unit else float(q.to("").magnitude)
    except pint.DimensionalityError:
        raise InputError(file, field, f"{example} (unit family: {family})", value) from None
    if not math.isfinite(mag):
        raise InputError(file, field, f"a finite value: {example}", value)
    if positive and not mag > 0:
        raise InputError(file, field, f"a positive value: {example}", value)
    if nonnegative and mag < 0:
        raise InputError(file, field, f"a value >= 0: {example}", value)
    return mag


# ---- output boundary ---------------------------------------------------------------------
IN = 0.0254                      # m per inch
FT = 0.3048                      # m per foot
KIP = 4448.2216152605            # N per kip
MPH = 0.44704                    # m/s per mph
G_ACC = 9.80665                  # m/s^2
KIP_S2_IN = KIP / IN             # kg per kip*s^2/in
KSI = KIP / IN**2                # Pa per ksi
LBF = 4.4482216152605            # N per pound-force
LB = 0.45359237                  # kg per pound (mass)
PSF = LBF / FT**2                # Pa per psf (lbf/ft^2)
PSF_MASS = LB / FT**2            # kg/m^2 per lb/ft^2 (a mass per area)
LB_FT = LB / FT                  # kg/m per lb/ft (a mass per length)
PCF = LB / FT**3                 # kg/m^3 per lb/ft^3
LBF_PER_IN = LBF / IN            # N/m per lbf/in


def to_us(value_si, kind: str):
    """Convert an SI value to the US customary output unit of ``kind``."""
    factors = {
        "length_in": 1 / IN, "length_ft": 1 / FT, "force_kip": 1 / KIP, "accel_in_s2": 1 / IN,
        "vel_in_s": 1 / IN, "mass_kip_s2_in": 1 / KIP_S2_IN, "strain_ue": 1e6,
        "speed_mph": 1 / MPH, "moment_kip_in": 1 / (KIP * IN), "rot_kip_in_rad": 1 / (KIP * IN),
        "modulus_ksi": 1 / KSI, "inertia_in4": 1 / IN**4, "mass_per_length_kip_s2_in2": IN / KIP_S2_IN,
    }
    return value_si * factors[kind]
