"""How a quantity is written for people: one rounding and one unit per kind of quantity,
used by the checks' messages and by every human-facing renderer (``render/describe.py``),
so the same number reads the same in a message, a finding line and a popup.

- **angles** to 0.01 degree (``1.42°``);
- **lengths and areas** to 4 significant digits with their unit: ``m``/``m²`` for metres
  (projected x, y are taken as metres, ADCIRC's and SCHISM's convention for Cartesian grids,
  ICS = 1; geographic meshes measured on the sphere or in a local metric frame), ``deg``/
  ``deg²`` where a check works in the file's raw longitude/latitude;
- **elevations and depths** to a millimetre (``-12.345 m``);
- **ratios** (Courant numbers, quality, neighbour ratios) to 4 significant digits;
- **counts** as integers with the noun in the singular or plural (``1 boundary edge``);
- **coordinates** to 1e-6 degree (about 0.1 m) for lon/lat, 1e-3 of the unit for x, y.

Only human text is rounded: the JSON report keeps every value at full precision. This
module imports nothing but ``math`` and ``re``, so checks can use it without slowing start-up.
"""

from __future__ import annotations

import math
import re
from typing import Any

DEG = "°"


def sig(x: float, digits: int = 4) -> str:
    """``x`` to ``digits`` significant digits, without exponent between 1e-4 and 1e15 and
    without trailing zeros (``1234.5 -> 1235``, ``0.000123456 -> 0.0001235``)."""
    x = float(x)
    if not math.isfinite(x):
        return str(x)
    if x == 0:
        return "0"
    e = math.floor(math.log10(abs(x)))
    if not -5 <= e < 15:
        return f"{x:.{digits - 1}e}"
    d = digits - 1 - e
    r = round(x, d)
    if r != 0 and math.floor(math.log10(abs(r))) > e:  # 9.9996 -> 10.00: one digit fewer
        d -= 1
        r = round(x, d)
    return fixed(r, max(d, 0))


def fixed(x: float, decimals: int) -> str:
    """``x`` to ``decimals`` places, trailing zeros (and ``-0``) dropped."""
    if not math.isfinite(x):
        return str(x)
    s = f"{x:.{decimals}f}"
    if "." in s:
        s = s.rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def number(x: Any) -> str:
    """Any number for people: integers as integers, floats to 6 significant digits."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    if isinstance(x, int) or (math.isfinite(x) and x == int(x) and abs(x) < 1e15):
        return str(int(x))
    return f"{x:.6g}"


def angle(x: float) -> str:
    """An angle in degrees to 0.01° (``1.42°``)."""
    return f"{x:.2f}{DEG}" if math.isfinite(x) else str(x)


def limit(x: float, unit: str = "") -> str:
    """A threshold as the rule file gives it (``10°``, ``0.5``, ``1 m``)."""
    if unit == "×":
        return f"×{x:g}"
    return f"{x:g}{'' if unit in ('', DEG) else ' '}{unit}"


def length(x: float, unit: str = "m") -> str:
    """A length to 4 significant digits with its unit (``12.35 m``, ``0.001234 deg``)."""
    return f"{sig(x)} {unit}"


def area(x: float, unit: str = "m²") -> str:
    """An area to 4 significant digits with its unit (``1.664e+04 m²`` is ``16640 m²``)."""
    return f"{sig(x)} {unit}"


def elevation(x: float, unit: str = "m") -> str:
    """An elevation or depth to a millimetre (``-12.346 m``)."""
    return f"{fixed(x, 3)} {unit}" if math.isfinite(x) else str(x)


def ratio(x: float) -> str:
    """A dimensionless ratio to 4 significant digits."""
    return sig(x)


def seconds(x: float, rounding: str = "nearest") -> str:
    """A duration to 4 significant digits (``12.35 s``); ``rounding="down"``/``"up"`` rounds
    towards the safe side of a bound (the largest stable time step is never written above
    itself, the smallest accurate one never below)."""
    if not math.isfinite(x) or x == 0 or rounding == "nearest":
        return f"{sig(x)} s"
    q = 10.0 ** (math.floor(math.log10(abs(x))) - 3)
    r = (math.floor if rounding == "down" else math.ceil)(x / q) * q  # errs on the safe side
    return f"{sig(r)} s"


def times(x: float) -> str:
    """A ratio written as a factor (``×19.02``)."""
    return f"×{sig(x)}"


def percent(fraction: float) -> str:
    """A fraction as a percentage to 3 significant digits (``12.5%``)."""
    return f"{sig(100 * fraction, 3)}%"


def count(n: int, one: str, many: str | None = None) -> str:
    """``n`` and the noun in the right number: ``1 boundary edge``, ``2 boundary edges``."""
    return f"{n} {noun(n, one, many)}"


def noun(n: int, one: str, many: str | None = None) -> str:
    """The singular for 1, else the plural (``one + 's'`` unless given)."""
    return one if n == 1 else (many if many is not None else one + "s")


# Plural nouns of the checks' messages and their singulars.
_SINGULAR = {"faces": "face", "vertices": "vertex", "edges": "edge", "nodes": "node",
             "loops": "loop", "boundaries": "boundary", "elements": "element",
             "pairs": "pair", "lines": "line", "holes": "hole", "components": "component",
             "segments": "segment", "measures": "measure", "thresholds": "threshold"}
_PLURAL_WORD = re.compile(r"\b(" + "|".join(_SINGULAR) + r")\b")


def singular(phrase: str) -> str:
    """A plural noun phrase in the singular: its first plural noun made singular
    (``"edges with more than two faces" -> "edge with more than two faces"``)."""
    return _PLURAL_WORD.sub(lambda m: _SINGULAR[m.group(1)], phrase, count=1)


def plan_unit(geographic: bool) -> str:
    """The unit of raw plan-view x, y: degrees for lon/lat, metres for projected."""
    return "deg" if geographic else "m"


def coordinate(x: float | None, geographic: bool) -> str:
    """One coordinate: 1e-6 degree for lon/lat, 1e-3 (a millimetre) for projected x, y."""
    if x is None or not math.isfinite(x):
        return str(x)
    return fixed(x, 6 if geographic else 3)


def point(x: float, y: float, geographic: bool) -> str:
    """``(x, y)`` at the precision of :func:`coordinate`."""
    return f"({coordinate(x, geographic)}, {coordinate(y, geographic)})"


# What a finding's ``value`` measures, by check code: (kind, unit for projected x, y, unit
# for lon/lat). The unit differs where the check measures the file's raw coordinates.
VALUES: dict[str, tuple[str, str, str]] = {
    "S101": ("index", "", ""), "S105": ("label", "", ""),
    "M201": ("count", "", ""), "M202": ("count", "", ""), "M204": ("count", "", ""),
    "T302": ("count", "", ""), "T303": ("area", "m²", "deg²"), "T305": ("ratio", "", ""),
    "G401": ("angle", DEG, DEG), "G403": ("angle", DEG, DEG), "G402": ("ratio", "", ""),
    "G404": ("area", "m²", "m²"), "G405": ("area", "m²", "m²"), "G406": ("count", "", ""),
    "G407": ("times", "", ""),
    "R801": ("ratio", "", ""), "R802": ("elevation", "m", "m"), "R803": ("ratio", "", ""),
    "R804": ("ratio", "", ""), "R805": ("count", "", ""), "R806": ("index", "", ""),
    "B701": ("count", "", ""), "B704": ("count", "", ""), "B705": ("count", "", ""),
    "B706": ("area", "m²", "deg²"), "B708": ("length", "m", "deg"),
    "F501": ("count", "", ""), "F502": ("count", "", ""), "F503": ("count", "", ""),
}


def value(code: str | None, v: Any, geographic: bool = False) -> str:
    """A finding's value rounded to what it measures, with its unit (``VALUES``)."""
    if isinstance(v, str) or v is None or isinstance(v, bool):
        return str(v)
    if not math.isfinite(v):
        return str(v)
    kind, unit_xy, unit_geo = VALUES.get(code or "", ("", "", ""))
    unit = unit_geo if geographic else unit_xy
    if kind == "angle":
        return angle(v)
    if kind in ("count", "index", "label"):
        return number(round(v)) if v == round(v) else number(v)
    if kind == "ratio":
        return ratio(v)
    if kind == "times":
        return times(v)
    if kind == "elevation":
        return elevation(v, unit)
    if kind in ("area", "length"):
        return f"{sig(v)} {unit}"
    return number(v)
