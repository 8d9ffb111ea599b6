"""The range checks of the autopilot's parameter records, and the error naming a field.

A ``FieldError`` (a :class:`simlink.config.ConfigError`) names a dataclass field; the
config loader re-raises it naming the file and the dotted key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from simlink.config import ConfigError, show_value


def _bound(value: float, scale: float, up: bool) -> str:
    """A bound in display units; a converted bound rounded inward to 4 digits."""
    if scale == 1.0 or value == 0.0 or not math.isfinite(value):
        return show_value(value)
    x = value * scale
    q = 10.0 ** (3 - math.floor(math.log10(abs(x))))
    return show_value((math.ceil(x * q) if up else math.floor(x * q)) / q)


@dataclass(frozen=True, slots=True)
class Interval:
    """The allowed range of one parameter (in its SI unit); an infinite end is no bound.

    Only finite values pass, unless ``inf_ok`` (a parameter where inf means "off") lets
    +inf through an unbounded upper end. NaN never passes.
    """

    low: float = -math.inf
    high: float = math.inf
    low_closed: bool = False  #: True: ``low`` itself is allowed
    high_closed: bool = True  #: True: ``high`` itself is allowed
    unit: str = ""  #: SI unit shown after the range ("" for none)
    inf_ok: bool = False  #: True: +inf is allowed (with ``high = inf``)

    def contains(self, value: float) -> bool:
        """Whether ``value`` is inside (NaN is not)."""
        v = float(value)
        if math.isinf(v):
            return self.inf_ok and v > 0 and math.isinf(self.high)
        above = v >= self.low if self.low_closed else v > self.low
        below = v <= self.high if self.high_closed else v < self.high
        return above and below

    def text(self, scale: float = 1.0, unit: str | None = None) -> str:
        """``must be in (0, 0.6] rad`` / ``must be > 0`` in units of ``scale`` x SI."""
        unit = self.unit if unit is None else unit
        lo, hi = _bound(self.low, scale, up=True), _bound(self.high, scale, up=False)
        if math.isinf(self.high):
            words = f"must be {'>=' if self.low_closed else '>'} {lo}"
        elif math.isinf(self.low):
            words = f"must be {'<=' if self.high_closed else '<'} {hi}"
        else:
            words = (
                f"must be in {'[' if self.low_closed else '('}{lo}, "
                f"{hi}{']' if self.high_closed else ')'}"
            )
        words = f"{words} {unit}" if unit else words
        return f"{words} or inf" if self.inf_ok and math.isinf(self.high) else words


class FieldError(ConfigError):
    """A dataclass field (or one element of a vector field) outside its range.

    The message names the field (``gamma must be in (0, 10000], got -5``); the config
    loader re-raises it naming the file and the dotted key, in the key's units.
    """

    def __init__(
        self,
        field_name: str,
        value: object,
        need: Interval | str,
        *,
        index: int | None = None,
        axes: tuple[str, ...] = (),
        note: str = "",
        got: str | None = None,
    ) -> None:
        self.field = field_name  #: the dataclass field
        self.value = value  #: the offending value (SI; the element for a vector field)
        self.need = need  #: the allowed range, or what is required in words
        self.index = index  #: element of a vector field, or None
        self.axis = axes[index] if index is not None and index < len(axes) else ""
        self.note = note  #: why the range is what it is (shown in parentheses)
        self.got = got  #: what was found, if not just the value
        super().__init__(self.describe(field_name))

    def describe(
        self,
        name: str,
        *,
        element: bool = True,
        scale: float = 1.0,
        unit: str | None = None,
        value: object = None,
    ) -> str:
        """The message for ``name`` (the field, or a quoted config key).

        Parameters
        ----------
        name : str
            What to call the parameter.
        element : bool
            Name the offending element of a vector field.
        scale, unit : float, str
            Show a range in units of ``scale`` x SI named ``unit`` (the config's degrees).
        value : object, optional
            The value to show (the config's own); default: the SI value times ``scale``.
        """
        where = ""
        if element and self.index is not None:
            where = f" element {self.index}" + (f" ({self.axis})" if self.axis else "")
        need = self.need.text(scale, unit) if isinstance(self.need, Interval) else self.need
        note = f" ({self.note})" if self.note else ""
        if self.got is not None:
            got = self.got
        elif value is not None:
            got = show_value(value)
        elif scale != 1.0 and isinstance(self.value, int | float | np.number):
            got = show_value(float(self.value) * scale)
        else:
            got = show_value(self.value)
        return f"{name}{where} {need}{note}, got {got}"


def check_range(field_name: str, value: float, allowed: Interval, note: str = "") -> None:
    """Raise ``FieldError`` unless ``value`` is inside ``allowed``."""
    if not allowed.contains(value):
        raise FieldError(field_name, value, allowed, note=note)


def check_elements(
    field_name: str,
    values: npt.NDArray[np.float64],
    allowed: Interval,
    axes: tuple[str, ...] = (),
    note: str = "",
) -> None:
    """Raise ``FieldError`` naming the first element of ``values`` outside ``allowed``."""
    for i, v in enumerate(values):
        if not allowed.contains(v):
            raise FieldError(field_name, float(v), allowed, index=i, axes=axes, note=note)
