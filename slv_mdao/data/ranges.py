"""Valid ranges of physical values and the unit-slip hint: one helper for every input.

A :class:`Range` is the interval a value must lie in to be physical for a small solid
launcher, with open or closed ends, its units and the physical reason. Every numeric input
of the program (``[mission]``, ``[variables]``, ``[constraints]``, ``[parameters]``,
``[paper_reference]``, the catalog's columns, the material and propellant files) is
checked against one. A value outside its range is refused; when the value times or
divided by a common unit factor (km and m, mm and m, kN and N, bar and Pa, MPa and Pa, s
and m/s for a specific impulse, per cent and a fraction) would lie inside, the message
says which unit the value looks like it was written in, e.g. ``1390`` for a diameter in
metres: "looks like mm (1390 mm = 1.39 m)".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from slv_mdao.data.earth import G0

#: The common unit slips of each unit: units -> ((unit written instead, its size in the
#: units), ...), tried in this order. ``None`` is a dimensionless quantity.
UNIT_SLIPS: dict[str | None, tuple[tuple[str, float], ...]] = {
    "m": (("km", 1e3), ("mm", 1e-3), ("cm", 1e-2), ("um", 1e-6)),
    "m**2": (("cm**2", 1e-4), ("mm**2", 1e-6)),
    "kg": (("t", 1e3), ("g", 1e-3)),
    "Pa": (("bar", 1e5), ("kPa", 1e3), ("MPa", 1e6), ("GPa", 1e9), ("hPa", 1e2)),
    "N": (("kN", 1e3), ("MN", 1e6)),
    "m/s": (("km/s", 1e3), ("mm/s", 1e-3)),
    "kg/s": (("t/s", 1e3), ("g/s", 1e-3)),
    "kg/m**3": (("g/cm**3", 1e3),),
    "J/kg/degK": (("kJ/(kg K)", 1e3),),
    "s": (("min", 60.0), ("ms", 1e-3)),
    "deg": (("rad", 180.0 / math.pi),),
    "MUSD": (("USD", 1e-6), ("kUSD", 1e-3)),
    "month": (("year", 12.0),),
    None: (("%", 1e-2),),
}

#: The slip of a specific impulse given in seconds instead of m/s (``Isp = c / g0``).
ISP_SLIPS: tuple[tuple[str, float], ...] = (("s", G0),) + UNIT_SLIPS["m/s"]

#: The factor tried for units without a slip of their own.
GENERIC_FACTOR = 1e3


@dataclass(frozen=True)
class Range:
    """The physically valid interval of one input.

    Attributes
    ----------
    lo, hi : float
        Ends of the interval (``math.inf`` for no upper end).
    units : str or None
        Units of the value (OpenMDAO's spelling; None: dimensionless).
    reason : str
        The physical reason for the ends (shown in ``docs/case-files.md``).
    lo_open, hi_open : bool
        True when the end itself is excluded (``k > 1``: ``lo = 1``, ``lo_open``).
    slips : tuple of (str, float) or None
        Unit slips to suggest (default: :data:`UNIT_SLIPS` of ``units``).
    """

    lo: float
    hi: float
    units: str | None
    reason: str
    lo_open: bool = False
    hi_open: bool = False
    slips: tuple[tuple[str, float], ...] | None = None

    def __contains__(self, value: float) -> bool:
        if not math.isfinite(value):
            return False
        above = value > self.lo if self.lo_open else value >= self.lo
        below = value < self.hi if self.hi_open else value <= self.hi
        return above and below

    def interval(self) -> str:
        """The interval in mathematical notation, e.g. ``(0, 1]``."""
        left = "(" if self.lo_open else "["
        right = ")" if self.hi_open or math.isinf(self.hi) else "]"
        hi = "inf" if math.isinf(self.hi) else f"{self.hi:g}"
        return f"{left}{self.lo:g}, {hi}{right}"

    def expected(self) -> str:
        """The interval in words with its units, e.g. ``between 0.1 and 5 m``."""
        unit = f" {self.units}" if self.units else ""
        lo = f"{self.lo:g}"
        if math.isinf(self.hi):
            return f"{'above' if self.lo_open else 'at least'} {lo}{unit}"
        hi = f"{self.hi:g}"
        if not self.lo_open and not self.hi_open:
            return f"between {lo} and {hi}{unit}"
        if self.lo_open and self.hi_open:
            return f"strictly between {lo} and {hi}{unit}"
        if self.lo_open:
            return f"above {lo} and at most {hi}{unit}"
        return f"at least {lo} and below {hi}{unit}"

    def problem(self, value: float) -> str | None:
        """Why ``value`` is refused (with the unit-slip hint), or None if it is valid."""
        if value in self:
            return None
        if not math.isfinite(value):
            return "must be finite"
        msg = f"is not physical: expected {self.expected()}"
        hint = unit_slip(value, self)
        return f"{msg}; {hint}" if hint else msg


def unit_slip(value: float, rng: Range) -> str | None:
    """The unit a value outside ``rng`` looks like it was written in, or None.

    Parameters
    ----------
    value : float
        The refused value.
    rng : Range
        Its valid range.

    Returns
    -------
    str or None
        E.g. ``"looks like mm (1390 mm = 1.39 m)"`` when ``value`` times the size of a
        common unit lies in ``rng``; ``"looks like a factor of 1000 off (...)"`` for units
        without named slips; None when no factor helps (a zero, a negative value, a value
        that is simply wrong).
    """
    if not math.isfinite(value) or value == 0.0 or value in rng:
        return None
    units = f" {rng.units}" if rng.units else ""
    slips = rng.slips if rng.slips is not None else UNIT_SLIPS.get(rng.units)
    fits = [(label, value * size) for label, size in slips or () if value * size in rng]
    if fits:
        # more than one may fit (1520 for a strength in Pa: bar or MPa); the likeliest
        # lands nearest the middle of the range, on a log scale
        label, fixed = min(fits, key=lambda f: abs(math.log(abs(f[1]) / _middle(rng))))
        if label == "%":
            return f"looks like a percentage ({value:g} % = {fixed:g})"
        return f"looks like {label} ({value:g} {label} = {fixed:g}{units})"
    if slips is None:
        for fixed, how in (
            (value / GENERIC_FACTOR, f"{value:g} / 1000"),
            (value * GENERIC_FACTOR, f"{value:g} * 1000"),
        ):
            if fixed in rng:
                return f"looks like a factor of 1000 off ({how} = {fixed:g}{units})"
    return None


def _middle(rng: Range) -> float:
    """A typical magnitude of ``rng``: the geometric mean of its ends, when it has one."""
    if rng.lo > 0.0 and math.isfinite(rng.hi):
        return math.sqrt(rng.lo * rng.hi)
    if math.isfinite(rng.hi):
        return 0.5 * (max(rng.lo, 0.0) + rng.hi)
    return max(abs(rng.lo), 1.0) * 10.0


#: Longest piece of a user's file echoed in a message.
ECHO_CHARS = 40


def clip(text: object, limit: int = ECHO_CHARS) -> str:
    """``text`` as a string of at most ``limit`` characters (``...`` marks a cut)."""
    s = str(text)
    return s if len(s) <= limit else s[: limit - 3] + "..."
