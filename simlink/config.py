"""The strict TOML reader of every config and scenario file, with overrides.

Every error is one :class:`ConfigError` line ``<file>: '<dotted.key>' <why, with the unit>``:

- a key the reader does not take: ``'control.ntd.foo' is not a known key (the table
  takes: damping_ratio, delta, gamma, substeps)``;
- a key it needs and the file lacks: ``'gps.latency_s' is missing``;
- a value of the wrong type: ``'geometry.span_m' must be a number, got 'wide'``;
- a value out of its range: ``'actuators.elevator.limit_deg' must be in [0.1, 90] deg,
  got 100``.

An element of an array of tables is named by its index from 0: ``'segment[1].alpha_deg'``.
A file that is absent or not TOML is ``<file>: no such config file`` / ``<file>: not valid
TOML: ...``. Units are read off the key's name (``_deg_s`` is deg/s, ``_kg_m2`` kg m^2),
the project's naming rule.
"""

from __future__ import annotations

import copy
import math
import sys
import tomllib
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ConfigError",
    "Table",
    "apply_overrides",
    "default_config_path",
    "load_toml",
    "parse_overrides",
    "show_value",
    "unit_of_key",
]


class ConfigError(ValueError):
    """A config or scenario file is absent, not TOML, or has a missing, unknown or bad key.

    The message is one line naming the file and the dotted key.
    """


def show_value(value: object) -> str:
    """A value as an error message shows it: numbers exactly (40.0 as 40), else repr.

    Parameters
    ----------
    value : object
        What the file (or a caller) gave.

    Returns
    -------
    str
        ``40``, ``0.25``, ``'wide'``, ``True``, ``[1, 2]``.
    """
    if isinstance(value, bool | np.bool_ | str):
        return repr(value)
    if isinstance(value, int | np.integer):
        return str(int(value))
    if isinstance(value, float | np.floating):
        text = repr(float(value))
        return text[:-2] if text.endswith(".0") else text
    return repr(value)


#: Key suffix -> the unit it names (STYLE: names carry the unit), longest first.
_UNIT_SUFFIXES = sorted(
    {
        "_deg_s_rt_hz": "deg/s/sqrt(Hz)",
        "_deg_s_rt_s": "deg/s/sqrt(s)",
        "_deg_h_sqrt_h": "deg/h/sqrt(h)",
        "_deg_sqrt_h": "deg/sqrt(h)",
        "_deg_h": "deg/h",
        "_deg_s": "deg/s",
        "_deg": "deg",
        "_rad_s": "rad/s",
        "_rad": "rad",
        "_m_s_sqrt_h": "m/s/sqrt(h)",
        "_m_s2": "m/s^2",
        "_m_s": "m/s",
        "_m2": "m^2",
        "_m": "m",
        "_mg_sqrt_h": "mg/sqrt(h)",
        "_mg": "mg",
        "_kg_m2_s": "kg m^2/s",
        "_kg_m2": "kg m^2",
        "_kg": "kg",
        "_nm": "N m",
        "_us": "us",
        "_s": "s",
        "_hz": "Hz",
        "_pa": "Pa",
        "_k": "K",
        "_gauss": "gauss",
    }.items(),
    key=lambda item: -len(item[0]),
)


def unit_of_key(key: str) -> str:
    """The unit a key's name states (``"rate_limit_deg_s"`` -> ``"deg/s"``), or ``""``.

    Parameters
    ----------
    key : str
        A key of a config file.

    Returns
    -------
    str
        The unit, as error messages write it; ``""`` for a dimensionless key.
    """
    return next((unit for suffix, unit in _UNIT_SUFFIXES if key.endswith(suffix)), "")


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class Table:
    """Strict view of one TOML table: every key must be taken, no key may be left.

    Parameters
    ----------
    data : object
        The parsed table (anything else is an error naming ``name``).
    file : str or Path
        The file, named in every error.
    name : str
        The table's dotted key (``""`` for the file's top level).
    """

    def __init__(self, data: object, file: str | Path, name: str = "") -> None:
        self.file = str(file)
        self.name = name
        if not isinstance(data, dict):
            raise ConfigError(f"{self.file}: '{name}' must be a table, got {data!r}")
        self.data: dict[str, Any] = data
        self._taken: set[str] = set()

    def dotted(self, key: str) -> str:
        """The dotted name of one of this table's keys.

        Parameters
        ----------
        key : str
            A key of this table.

        Returns
        -------
        str
            ``<table>.<key>``, or ``key`` at the file's top level.
        """
        return f"{self.name}.{key}" if self.name else key

    def error(self, key: str, why: str) -> ConfigError:
        """``<file>: '<dotted.key>' <why>``.

        Parameters
        ----------
        key : str
            The key at fault.
        why : str
            What is wrong, with the unit (``"must be > 0 m/s, got -1"``).

        Returns
        -------
        ConfigError
            The error, for the caller to raise.
        """
        return ConfigError(f"{self.file}: '{self.dotted(key)}' {why}")

    def keys(self) -> list[str]:
        """The keys the file has in this table, in its order (for tables of named entries)."""
        return list(self.data)

    def take(self, key: str) -> Any:
        """The raw value of a key the table must have.

        Parameters
        ----------
        key : str
            The key; it counts as taken for :meth:`finish`.

        Returns
        -------
        Any
            The parsed TOML value.

        Raises
        ------
        ConfigError
            If the key is missing.
        """
        if key not in self.data:
            raise self.error(key, "is missing")
        self._taken.add(key)
        return self.data[key]

    def number(
        self, key: str, low: float | None = None, high: float | None = None, unit: str | None = None
    ) -> float:
        """A number (an integer in the file is read as a float), finite in ``[low, high]``.

        Parameters
        ----------
        key : str
            The key.
        low, high : float, optional
            The closed range allowed (a value must then be finite); a missing end is no
            bound. Without either, any number passes (inf and nan too: the caller checks).
        unit : str, optional
            The unit shown with the range; default: the one the key's name states.

        Returns
        -------
        float
            The value, in the unit the key's name states.
        """
        value = self.take(key)
        if not _is_number(value):
            raise self.error(key, f"must be a number, got {value!r}")
        self._check(key, value, low, high, unit)
        return float(value)

    def integer(
        self, key: str, low: float | None = None, high: float | None = None, unit: str | None = None
    ) -> int:
        """An integer (not a float, even 4.0) in ``[low, high]`` (a missing end is no bound).

        Parameters
        ----------
        key : str
            The key.
        low, high : float, optional
            The closed range allowed; a missing end is no bound.
        unit : str, optional
            The unit shown with the range; default: the one the key's name states.

        Returns
        -------
        int
            The value.
        """
        value = self.take(key)
        if not isinstance(value, int) or isinstance(value, bool):
            raise self.error(key, f"must be an integer, got {value!r}")
        self._check(key, value, low, high, unit)
        return value

    def boolean(self, key: str) -> bool:
        """``true`` or ``false``.

        Parameters
        ----------
        key : str
            The key.

        Returns
        -------
        bool
            The value.
        """
        value = self.take(key)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def text(self, key: str) -> str:
        """A string.

        Parameters
        ----------
        key : str
            The key.

        Returns
        -------
        str
            The value.
        """
        value = self.take(key)
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {value!r}")
        return value

    def choice(self, key: str, options: Sequence[str]) -> str:
        """One of ``options``.

        Parameters
        ----------
        key : str
            The key.
        options : Sequence of str
            The allowed values.

        Returns
        -------
        str
            The value, one of ``options``.
        """
        value = self.take(key)
        if value not in options or not isinstance(value, str):
            words = " or ".join(repr(o) for o in options)
            raise self.error(key, f"must be {words}, got {value!r}")
        return value

    def vector(
        self,
        key: str,
        size: int = 3,
        low: float | None = None,
        high: float | None = None,
        unit: str | None = None,
        what: str = "",
    ) -> tuple[float, ...]:
        """A list of ``size`` finite numbers, each in ``[low, high]``.

        Parameters
        ----------
        key : str
            The key.
        size : int
            How many numbers.
        low, high : float, optional
            The closed range of every element, as for :meth:`number`.
        unit : str, optional
            The unit shown with the range; default: the one the key's name states.
        what : str
            What the elements are, for the message (``"roll, pitch, yaw"``).

        Returns
        -------
        tuple of float
            The ``size`` values, in the unit the key's name states.
        """
        value = self.take(key)
        if not isinstance(value, list) or len(value) != size or not all(map(_is_number, value)):
            words = f"a list of {size} numbers" + (f" ({what})" if what else "")
            raise self.error(key, f"must be {words}, got {value!r}")
        for i, v in enumerate(value):
            self._check(key, v, low, high, unit, f"element {i} ")
        return tuple(float(v) for v in value)

    def sub(self, key: str) -> Table:
        """The sub-table ``key`` (of the same reader class).

        Parameters
        ----------
        key : str
            The key of the sub-table.

        Returns
        -------
        Table
            A strict view of it, named ``<table>.<key>``.
        """
        return type(self)(self.take(key), self.file, self.dotted(key))

    def tables(self, key: str) -> list[Table]:
        """The array of tables ``key`` (``[[key]]``), each named ``key[i]``.

        Parameters
        ----------
        key : str
            The key of the array of tables.

        Returns
        -------
        list of Table
            One strict view per entry, at least one.
        """
        value = self.take(key)
        if not isinstance(value, list) or not value:
            raise self.error(key, f"must be one or more [[{key}]] tables, got {value!r}")
        return [type(self)(v, self.file, f"{self.dotted(key)}[{i}]") for i, v in enumerate(value)]

    def finish(self) -> None:
        """Refuse a key of the file that nothing took."""
        unknown = sorted(set(self.data) - self._taken)
        if unknown:
            known = ", ".join(sorted(self._taken)) or "nothing"
            raise self.error(unknown[0], f"is not a known key (the table takes: {known})")

    def _check(
        self,
        key: str,
        value: float,
        low: float | None,
        high: float | None,
        unit: str | None,
        where: str = "",
    ) -> None:
        if low is None and high is None:
            return
        lo = -math.inf if low is None else low
        hi = math.inf if high is None else high
        if lo <= value <= hi and math.isfinite(value):
            return
        if math.isinf(hi):
            need = f">= {show_value(lo)}"
        elif math.isinf(lo):
            need = f"<= {show_value(hi)}"
        else:
            need = f"in [{show_value(lo)}, {show_value(hi)}]"
        unit = unit_of_key(key) if unit is None else unit
        need = f"{need} {unit}" if unit else need
        raise self.error(key, f"{where}must be {need}, got {show_value(value)}")


def load_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    dict
        Its contents.

    Raises
    ------
    ConfigError
        ``<file>: no such config file`` or ``<file>: not valid TOML: ...``.
    """
    file = Path(path)
    try:
        return tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{file}: no such config file") from None
    except OSError as exc:
        raise ConfigError(f"{file}: cannot be read: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: not valid TOML: {exc}") from None


def default_config_path(name: str) -> Path:
    """Find a shipped config: ``./configs``, the source checkout, then the installed copy.

    Parameters
    ----------
    name : str
        File name inside ``configs/``, e.g. ``"plant.toml"`` or ``"scenarios/paper.toml"``.

    Returns
    -------
    Path
        The first existing candidate (the ``./configs`` one if none exists).
    """
    candidates = [
        Path.cwd() / "configs" / name,
        Path(__file__).resolve().parents[1] / "configs" / name,
        Path(sys.prefix) / "share" / "f16-tsmc-sitl" / "configs" / name,
    ]
    return next((c for c in candidates if c.is_file()), candidates[0])


def apply_overrides(data: dict[str, Any], overrides: dict[str, Any], file: str) -> dict[str, Any]:
    """A copy of parsed TOML with dotted keys replaced (``{"a.b.c": 1}``).

    Parameters
    ----------
    data : dict
        Parsed TOML.
    overrides : dict
        Dotted key -> new value. The key must already exist in the file.
    file : str
        The file's name, for errors.

    Returns
    -------
    dict
        The updated copy (``data`` is not changed).

    Raises
    ------
    ConfigError
        ``<file>: '<dotted.key>' is not a key of the file (an override replaces one)``.
    """
    result = copy.deepcopy(data)
    for dotted, value in overrides.items():
        *parents, leaf = dotted.split(".")
        table: Any = result
        for part in parents:
            table = table.get(part) if isinstance(table, dict) else None
        if not isinstance(table, dict) or leaf not in table:
            raise ConfigError(
                f"{file}: '{dotted}' is not a key of the file (an override replaces one)"
            )
        table[leaf] = value
    return result


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` command-line pairs into overrides (a value is read as TOML, else text).

    Parameters
    ----------
    items : list of str
        ``dotted.key=value`` pairs, as given to ``--set``.

    Returns
    -------
    dict
        Dotted key -> value.

    Raises
    ------
    ConfigError
        If an item has no ``=`` or no key.
    """
    out: dict[str, Any] = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set {item!r}: expected dotted.key=value")
        try:
            out[key.strip()] = tomllib.loads(f"v = {text.strip()}")["v"]
        except tomllib.TOMLDecodeError:
            out[key.strip()] = text.strip()
    return out
