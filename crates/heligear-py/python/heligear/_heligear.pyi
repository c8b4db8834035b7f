# Type stub of the extension module heligear._heligear (crates/heligear-py/src/lib.rs).
# Kept in line with the module by `python -m mypy.stubtest heligear._heligear`
# (scripts/test-python.sh). Units: SI unless the name says otherwise.

import os
import pathlib
from collections.abc import Iterator, Mapping
from typing import Any, Final, Literal, final, overload

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "__version__",
    "CHANNELS",
    "METRICS",
    "SHAFT_METRICS",
    "STATE_COLUMNS",
    "HeligearError",
    "ConfigError",
    "IntegrationError",
    "MemoryLimitError",
    "HeligearWarning",
    "Config",
    "Result",
    "Sweep",
    "load_config",
    "simulate",
    "sweep",
    "params",
    "modes",
    "estimate",
    "report",
]

__version__: Final[str]
CHANNELS: Final[tuple[str, ...]]
"""Acceleration channels: pinion_y, gear_y, pinion_z, gear_z, torsional."""
METRICS: Final[tuple[str, ...]]
"""Metric columns of a summary row, in order (the 56 of every case: 25
acceleration measures, separation_fraction, backside_fraction, then kv_peak,
kv_rms, kv_iso6336 (NaN without the geometric form), dte_rms_um, dte_pp_um,
dte_mesh1_um..dte_mesh3_um, static_te_um, and per support pinion_y, gear_y,
pinion_z, gear_z: S_bearing_rms_n, S_bearing_peak_n,
S_bearing_mesh1_n..S_bearing_mesh3_n)."""
STATE_COLUMNS: Final[tuple[str, ...]]
"""The 10 state columns of timeseries.csv and of Result.state, Result.poincare
and Result.final_state: y_p_m, y_g_m, z_p_m, z_g_m, x_m, then y_p_m_s ..
x_m_s (velocities)."""
SHAFT_METRICS: Final[tuple[str, ...]]
"""The 41 metric columns that follow METRICS with per-tooth pitch deviations:
per channel C the shaft orders and sidebands C_pinion1_g, C_pinion2_g, C_gear1_g,
C_gear2_g, C_mesh1_minus_pinion1_g, C_mesh1_plus_pinion1_g, C_mesh1_minus_gear1_g,
C_mesh1_plus_gear1_g, then min_pair_contact_fraction."""

class HeligearError(Exception):
    """Base class of every error heligear raises."""

class ConfigError(HeligearError):
    """A config that cannot be read, parsed, converted or validated (the CLI's message)."""

    key: str | None

class IntegrationError(HeligearError):
    """A simulation that diverged (the CLI's status message for the case)."""

    time: float
    case: str

class HeligearWarning(UserWarning):
    """A valid input where the model means little; the run goes on."""

class MemoryLimitError(HeligearError, MemoryError):
    """A run that needs more memory than the machine gives, raised before it allocates."""

    needed: float
    available: float | None

@final
class Config:
    """A heligear config: a TOML table and the source name used in messages.

    Relative data file names (per-tooth deviation CSVs, a tabulated transmission
    error or stiffness) are found in ``base_dir``: the file's folder for
    ``load_config``; for ``from_toml``/``from_dict`` the ``base_dir`` given, else
    the current working directory at the time the config is used.
    """

    @staticmethod
    def from_toml(
        text: str,
        source_name: str = "<string>",
        *,
        base_dir: str | os.PathLike[str] | None = None,
    ) -> Config: ...
    @staticmethod
    def from_dict(
        d: Mapping[str, Any],
        source_name: str = "<dict>",
        *,
        base_dir: str | os.PathLike[str] | None = None,
    ) -> Config:
        """Values: bool, int, float, str, lists, dicts, numpy scalars and 1-D
        numpy arrays (per-tooth deviations); 2-D arrays only as [sweep] values."""
    @property
    def source_name(self) -> str: ...
    @property
    def base_dir(self) -> pathlib.Path | None:
        """Folder of relative data file names; None: the working directory."""
    def confined(self) -> Config:
        """A copy that reads data files only from inside ``base_dir`` and
        quotes none of their content in errors (for workers and services)."""
    @property
    def is_confined(self) -> bool: ...
    def set(self, path: str, value: object) -> None: ...
    def get(self, path: str) -> Any: ...
    def remove(self, path: str) -> None: ...
    def validate(self) -> int: ...
    def to_toml(self) -> str: ...
    def to_dict(self) -> dict[str, Any]: ...
    def copy(self) -> Config: ...
    def __copy__(self) -> Config: ...
    def __deepcopy__(self, memo: object, /) -> Config: ...
    def __eq__(self, other: object, /) -> bool: ...
    def __reduce__(self) -> tuple[Any, tuple[str, str, pathlib.Path | None]]: ...

@final
class Result:
    """One simulated case: read-only float64 arrays, summary and parameters."""

    @property
    def case(self) -> str: ...
    @property
    def values(self) -> dict[str, int | float | bool | str]: ...
    @property
    def time(self) -> NDArray[np.float64]:
        """Sample times, s."""
    @property
    def acceleration(self) -> dict[str, NDArray[np.float64]]:
        """Accelerations by channel (CHANNELS; torsional alone in the dimensionless form), m/s^2."""
    @property
    def mesh_force(self) -> NDArray[np.float64]:
        """Dynamic normal mesh force, N."""
    @property
    def dynamic_transmission_error(self) -> NDArray[np.float64]:
        """Dynamic transmission error, m: the transmission error less its record mean."""
    @property
    def bearing_forces(self) -> dict[str, NDArray[np.float64]]:
        """Dynamic bearing forces k q + c q' by support (pinion_y, gear_y, pinion_z, gear_z; none in the dimensionless form), N."""
    @property
    def contact_force(self) -> NDArray[np.float64]:
        """Contact force, N: the mesh force in contact, exactly zero while the teeth are apart."""
    @property
    def mesh_deflection(self) -> NDArray[np.float64]:
        """Normal mesh deflection, m."""
    @property
    def transmission_error(self) -> NDArray[np.float64]:
        """Dynamic transmission error along the line of action, m."""
    @property
    def pinion_angular_acceleration(self) -> NDArray[np.float64]:
        """rad/s^2."""
    @property
    def gear_angular_acceleration(self) -> NDArray[np.float64]:
        """rad/s^2."""
    @property
    def poincare(self) -> NDArray[np.float64]:
        """State at the start of each recorded period of the excitation, shape (periods, 10)."""
    @property
    def state(self) -> NDArray[np.float64]:
        """State at each sample, shape (samples, 10), columns named by STATE_COLUMNS: y_p, y_g, z_p, z_g, x in m, then their velocities in m/s."""
    @property
    def final_state(self) -> NDArray[np.float64]: ...
    @property
    def separation_fraction(self) -> float: ...
    @property
    def backside_fraction(self) -> float: ...
    @property
    def mesh_frequency_hz(self) -> float: ...
    @property
    def steps_per_mesh_period(self) -> int: ...
    @property
    def recorded_mesh_periods(self) -> int: ...
    @property
    def period_mesh_periods(self) -> int:
        """Mesh periods after which the excitation repeats (lcm(z_p, z_g) with per-tooth errors)."""
    @property
    def shaft_teeth(self) -> tuple[int, int] | None:
        """(z_p, z_g) with per-tooth pitch deviations, else None."""
    @property
    def pair_contact_fractions(self) -> NDArray[np.float64]:
        """Per tooth pair of the hunting-tooth cycle, its loaded share of its time
        in the zone, in [0, 1]; empty without per-tooth pitch deviations."""
    @property
    def summary(self) -> dict[str, str | float]: ...
    @property
    def summary_row(self) -> str: ...
    @property
    def parameters(self) -> dict[str, Any]: ...
    def spectrum(
        self, channel: str, unit: Literal["m/s2", "m/s^2", "g"] = "m/s2"
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(frequency_hz, amplitude in m/s^2), 0 Hz to Nyquist."""
    def amplitudes(
        self, channel: str, unit: Literal["m/s2", "m/s^2", "g"] = "m/s2"
    ) -> dict[str, float]: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...

@final
class Sweep:
    """The runs of a sweep: the CLI's summary.csv, row by row and column by column."""

    @property
    def sweep_paths(self) -> list[str]: ...
    @property
    def header(self) -> list[str]: ...
    @property
    def cases(self) -> list[str]: ...
    @property
    def status(self) -> list[str]: ...
    @property
    def branches(self) -> list[str | None]: ...
    @property
    def values(self) -> list[dict[str, int | float | bool | str]]: ...
    @property
    def columns(self) -> list[str]: ...
    @property
    def summary(self) -> list[dict[str, Any]]: ...
    @property
    def rows(self) -> list[str]: ...
    @property
    def results(self) -> list[Result | None]: ...
    @property
    def jumps(self) -> list[dict[str, Any]]: ...
    @property
    def hysteresis(self) -> list[dict[str, Any]]: ...
    def to_csv(self) -> str: ...
    def statistics(self) -> dict[str, dict[str, Any]]: ...
    def exceedance(self, metric: str, limit: float) -> dict[str, Any]: ...
    def sensitivity(self) -> list[dict[str, Any]]: ...
    def to_numpy(self) -> dict[str, NDArray[np.float64]]: ...
    def to_dict(self) -> dict[str, Any]: ...
    def to_pandas(self) -> Any:
        """A pandas.DataFrame (pandas is not a dependency of heligear)."""
    def to_polars(self) -> Any:
        """A polars.DataFrame (pip install heligear[polars])."""
    def to_arrow(self) -> Any:
        """A pyarrow.Table (pip install heligear[arrow])."""
    @overload
    def __getitem__(self, key: int, /) -> dict[str, Any]: ...
    @overload
    def __getitem__(self, key: slice, /) -> list[dict[str, Any]]: ...
    @overload
    def __getitem__(self, key: str, /) -> Any: ...
    def __iter__(self) -> Iterator[dict[str, Any]]: ...
    def __contains__(self, name: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def __reduce__(self) -> tuple[Any, tuple[dict[str, Any]]]: ...

def load_config(path: str | os.PathLike[str]) -> Config: ...
def simulate(config: Config) -> Result: ...
def sweep(
    config: Config,
    sweep: Mapping[str, Any] | None = None,
    *,
    jobs: int | None = None,
    keep_results: bool = False,
    cases: range | None = None,
) -> Sweep: ...
def _plan(
    config: Config, sweep: Mapping[str, Any] | None = None
) -> tuple[Config, int, bool, int, int]: ...
def _run_cases(config: Config, start: int, stop: int, *, jobs: int | None = None) -> Sweep: ...

@final
class _Assembly:
    def __new__(cls, config: Config) -> _Assembly: ...
    def add(self, columns: dict[str, Any]) -> None: ...
    def finish(self) -> Sweep: ...
    def __len__(self) -> int: ...

def params(config: Config) -> dict[str, Any]: ...
def modes(config: Config) -> list[dict[str, Any]]: ...
def estimate(
    config: Config,
    measured_g: float,
    *,
    channel: str = "torsional",
    measure: str = "mesh1",
    jobs: int | None = None,
) -> dict[str, Any]: ...
def report(config: Config, *, jobs: int | None = None) -> dict[str, Any]: ...
