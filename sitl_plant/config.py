"""Load ``configs/plant.toml`` into frozen dataclasses and build the plant model from it.

Unknown and missing keys are errors that name the file and the key. Degrees appear only
in the file; they are converted here, once.
"""

from __future__ import annotations

import copy
import math
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sitl_plant.aero.tables import DAMPING_VARIANTS, load_aero_tables, load_engine_tables
from sitl_plant.atmosphere.adc import ATMOSPHERE_MODELS
from sitl_plant.dynamics.params import PlantParams, inertia_coefficients
from sitl_plant.simulation.model import PlantModel
from sitl_plant.units import SLUG_FT2_TO_KG_M2

if TYPE_CHECKING:
    from sitl_plant.sensor_config import SensorConfig

#: The book's rounded c1..c9 (English units; c3, c4, c7, c9 per slug ft^2).
BOOK_ROUNDED_COEFFICIENTS = (
    -0.770,
    0.02755,
    1.055e-4,
    1.642e-6,
    0.9604,
    1.759e-2,
    1.792e-5,
    -0.7336,
    1.587e-5,
)
_PER_INERTIA = (2, 3, 6, 8)  # indices of c3, c4, c7, c9


class ConfigError(ValueError):
    """A configuration file is missing a key, has an unknown one, or a bad value."""


class _Table:
    """A TOML table being read: tracks the keys taken so leftovers can be reported."""

    def __init__(self, data: dict[str, Any], file: Path, prefix: str = "") -> None:
        self._data, self._file, self._prefix, self._taken = data, file, prefix, set()

    def _name(self, key: str) -> str:
        return f"{self._prefix}{key}"

    def error(self, key: str, why: str) -> ConfigError:
        return ConfigError(f"{self._file}: key '{self._name(key)}': {why}")

    def take(self, key: str, kind: type | tuple[type, ...]) -> Any:
        if key not in self._data:
            raise ConfigError(f"{self._file}: missing key '{self._name(key)}'")
        self._taken.add(key)
        value = self._data[key]
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise self.error(key, f"expected {getattr(kind, '__name__', kind)}, got {value!r}")
        return value

    def number(self, key: str, low: float, high: float) -> float:
        value = self.take(key, float)
        if not (low <= value <= high) or not math.isfinite(value):
            raise self.error(key, f"{value} outside [{low}, {high}]")
        return value

    def choice(self, key: str, options: tuple[str, ...]) -> str:
        value = self.take(key, str)
        if value not in options:
            raise self.error(key, f"{value!r} is not one of {options}")
        return value

    def sub(self, key: str) -> _Table:
        return _Table(self.take(key, dict), self._file, f"{self._name(key)}.")

    def done(self) -> None:
        unknown = sorted(set(self._data) - self._taken)
        if unknown:
            raise ConfigError(f"{self._file}: unknown key '{self._name(unknown[0])}'")


@dataclass(frozen=True, slots=True)
class Loading:
    """Mass and c.g. of a named loading."""

    mass_kg: float  #: aircraft mass, kg, > 0
    xcg_frac_cbar: float  #: c.g., fraction of cbar, positive aft


@dataclass(frozen=True, slots=True)
class ServoLimits:
    """Position and rate limits of one surface, rad and rad/s."""

    limit_rad: float  #: symmetric position limit, rad
    rate_limit_rad_s: float  #: rate limit, rad/s


@dataclass(frozen=True, slots=True)
class Uncertainty:
    """The paper's uncertainty switches and magnitudes."""

    coefficient_scaling: bool  #: scale every aero coefficient by 1 + A sin(w t)
    coefficient_amplitude: float  #: A, -
    coefficient_omega_rad_s: float  #: w, rad/s
    moment_disturbance: bool  #: add D sin(w_d t) to L, M, N
    disturbance_amplitude_nm: tuple[float, float, float]  #: D, N m
    disturbance_omega_rad_s: float  #: w_d, rad/s


@dataclass(frozen=True, slots=True)
class PlantConfig:
    """The validated contents of ``configs/plant.toml``."""

    source: str  #: file the config was read from
    loading_name: str  #: name of the loading in use
    loadings: dict[str, Loading]  #: every named loading
    wing_area_m2: float  #: S, m^2
    span_m: float  #: b, m
    chord_m: float  #: cbar, m
    inertia_kg_m2: tuple[float, float, float, float]  #: Ixx, Iyy, Izz, Ixz, kg m^2
    engine_momentum_kg_m2_s: float  #: h_E, kg m^2/s
    inertia_coefficients: str  #: "exact" or "book_rounded"
    atmosphere: str  #: "stevens_lewis" or "isa1976"
    gravity_m_s2: float  #: g, m/s^2
    damping: str  #: DAMP table variant
    step_us: int  #: RK4 step, us
    actuator_bandwidth_rad_s: float  #: actuator lag, rad/s
    elevator: ServoLimits  #: elevator limits
    aileron: ServoLimits  #: aileron limits
    rudder: ServoLimits  #: rudder limits
    uncertainty: Uncertainty  #: the paper's uncertainties

    @property
    def loading(self) -> Loading:
        """The loading in use."""
        return self.loadings[self.loading_name]


def default_config_path(name: str) -> Path:
    """Find a shipped config: ``./configs``, the source checkout, then the installed copy.

    Parameters
    ----------
    name : str
        File name inside ``configs/``, e.g. ``"plant.toml"``.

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


def _servo(table: _Table) -> ServoLimits:
    limits = ServoLimits(
        math.radians(table.number("limit_deg", 0.1, 90.0)),
        math.radians(table.number("rate_limit_deg_s", 1.0, 2000.0)),
    )
    table.done()
    return limits


def _loadings(table: _Table) -> dict[str, Loading]:
    result = {}
    for name in list(table._data):
        sub = table.sub(name)
        result[name] = Loading(
            sub.number("mass_kg", 1000.0, 30000.0), sub.number("xcg_frac_cbar", 0.1, 0.5)
        )
        sub.done()
    table.done()
    return result


def _uncertainty(t: _Table) -> Uncertainty:
    amplitude = t.take("disturbance_amplitude_nm", list)
    if len(amplitude) != 3 or not all(isinstance(a, int | float) for a in amplitude):
        raise t.error("disturbance_amplitude_nm", "expected 3 numbers (roll, pitch, yaw)")
    result = Uncertainty(
        t.take("coefficient_scaling", bool),
        t.number("coefficient_amplitude", 0.0, 0.99),
        t.number("coefficient_omega_rad_s", 0.0, 1000.0),
        t.take("moment_disturbance", bool),
        (float(amplitude[0]), float(amplitude[1]), float(amplitude[2])),
        t.number("disturbance_omega_rad_s", 0.0, 1000.0),
    )
    t.done()
    return result


def parse_plant_config(data: dict[str, Any], source: str) -> PlantConfig:
    """Validate parsed TOML into a :class:`PlantConfig`.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    source : str
        Where it came from (named in errors).

    Returns
    -------
    PlantConfig
        The validated config.

    Raises
    ------
    ConfigError
        On a missing, unknown or out-of-range key (the message names file and key).
    """
    top = _Table(data, Path(source))
    loading_name = top.take("loading", str)
    loadings = _loadings(top.sub("loadings"))
    if loading_name not in loadings:
        raise top.error("loading", f"{loading_name!r} is not among {sorted(loadings)}")
    geo, inertia, env, aero = (
        top.sub("geometry"),
        top.sub("inertia"),
        top.sub("environment"),
        top.sub("aero"),
    )
    integ, act = top.sub("integration"), top.sub("actuators")
    config = PlantConfig(
        source=source,
        loading_name=loading_name,
        loadings=loadings,
        wing_area_m2=geo.number("wing_area_m2", 1.0, 1000.0),
        span_m=geo.number("span_m", 1.0, 100.0),
        chord_m=geo.number("chord_m", 0.1, 50.0),
        inertia_kg_m2=tuple(
            inertia.number(k, 0.0, 1e7)
            for k in (  # type: ignore[arg-type]
                "ixx_kg_m2",
                "iyy_kg_m2",
                "izz_kg_m2",
                "ixz_kg_m2",
            )
        ),
        engine_momentum_kg_m2_s=inertia.number("engine_momentum_kg_m2_s", -1e5, 1e5),
        inertia_coefficients=inertia.choice("coefficients", ("exact", "book_rounded")),
        atmosphere=env.choice("atmosphere", ATMOSPHERE_MODELS),
        gravity_m_s2=env.number("gravity_m_s2", 9.0, 10.5),
        damping=aero.choice("damping", DAMPING_VARIANTS),
        step_us=int(integ.take("step_us", int)),
        actuator_bandwidth_rad_s=act.number("bandwidth_rad_s", 0.1, 1000.0),
        elevator=_servo(act.sub("elevator")),
        aileron=_servo(act.sub("aileron")),
        rudder=_servo(act.sub("rudder")),
        uncertainty=_uncertainty(top.sub("uncertainty")),
    )
    if not 100 <= config.step_us <= 10000:
        raise integ.error("step_us", f"{config.step_us} outside [100, 10000]")
    for table in (geo, inertia, env, aero, integ, act, top):
        table.done()
    return config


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
        If an override names a key the file does not have.
    """
    result = copy.deepcopy(data)
    for dotted, value in overrides.items():
        *parents, leaf = dotted.split(".")
        table = result
        for part in parents:
            table = table.get(part) if isinstance(table, dict) else None
            if not isinstance(table, dict):
                raise ConfigError(f"{file}: override '{dotted}': no table '{part}'")
        if leaf not in table:
            raise ConfigError(f"{file}: override '{dotted}': no such key")
        table[leaf] = value
    return result


def load_plant_config(
    path: str | Path | None = None, overrides: dict[str, Any] | None = None
) -> PlantConfig:
    """Read and validate a plant config file (default: the shipped ``configs/plant.toml``).

    Parameters
    ----------
    path : str or Path, optional
        The file.
    overrides : dict, optional
        Dotted key -> value replacing keys of the file before validation.

    Returns
    -------
    PlantConfig
        The validated config.
    """
    file = Path(path) if path is not None else default_config_path("plant.toml")
    try:
        data = tomllib.loads(file.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{file}: no such config file") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: not valid TOML: {exc}") from None
    if overrides:
        data = apply_overrides(data, overrides, str(file))
    return parse_plant_config(data, str(file))


def plant_params(config: PlantConfig) -> PlantParams:
    """The kernels' parameter record for a config.

    Parameters
    ----------
    config : PlantConfig
        Validated config.

    Returns
    -------
    PlantParams
        Parameters in SI.
    """
    if config.inertia_coefficients == "book_rounded":
        c = [
            v / SLUG_FT2_TO_KG_M2 if i in _PER_INERTIA else v
            for i, v in enumerate(BOOK_ROUNDED_COEFFICIENTS)
        ]
    else:
        c = list(inertia_coefficients(*config.inertia_kg_m2))
    u = config.uncertainty
    return PlantParams(
        config.loading.mass_kg,
        config.loading.xcg_frac_cbar,
        config.wing_area_m2,
        config.span_m,
        config.chord_m,
        *c,
        config.engine_momentum_kg_m2_s,
        config.gravity_m_s2,
        ATMOSPHERE_MODELS.index(config.atmosphere),
        config.elevator.limit_rad,
        config.aileron.limit_rad,
        config.rudder.limit_rad,
        config.elevator.rate_limit_rad_s,
        config.aileron.rate_limit_rad_s,
        config.rudder.rate_limit_rad_s,
        config.actuator_bandwidth_rad_s,
        u.coefficient_scaling,
        u.coefficient_amplitude,
        u.coefficient_omega_rad_s,
        u.moment_disturbance,
        *u.disturbance_amplitude_nm,
        u.disturbance_omega_rad_s,
    )


def build_model(config: PlantConfig) -> PlantModel:
    """Assemble the plant model (parameters and tables) for a config.

    Parameters
    ----------
    config : PlantConfig
        Validated config.

    Returns
    -------
    PlantModel
        Ready to step.
    """
    return PlantModel.create(
        plant_params(config), load_aero_tables(config.damping), load_engine_tables(), config.step_us
    )


def load_sensor_config(
    path: str | Path | None = None, overrides: dict[str, Any] | None = None
) -> SensorConfig:
    """Read and validate a sensor config (default: the shipped ``configs/sensors.toml``).

    The sensor tables are read by :mod:`sitl_plant.sensor_config`, with this module's
    strict table reader; see :func:`sitl_plant.sensor_config.load_sensor_config`.

    Parameters
    ----------
    path : str or Path, optional
        The file.
    overrides : dict, optional
        Dotted key -> value replacing keys of the file before validation.

    Returns
    -------
    SensorConfig
        The validated config: the seed and every sensor's parameters, in SI.
    """
    # Imported here: sitl_plant.sensor_config builds on this module.
    from sitl_plant.sensor_config import load_sensor_config as load

    return load(path, overrides)


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, Any]:
    """``KEY=VALUE`` command-line pairs into overrides (a value is read as TOML, else text).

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
