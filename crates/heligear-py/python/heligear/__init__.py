"""heligear: nonlinear dynamics of a helical gear pair with pitch error.

A 6-DOF bending-torsion-axial lumped model (transverse, axial and rotational
motion of pinion and gear) with time-varying mesh stiffness, mesh damping,
backlash and a sinusoidal pitch error, integrated with fixed-step RK4. Every
number comes from the Rust core ``heligear-core``, the same code the
``heligear`` command line runs, so results agree with the CLI to the last
digit.

    import heligear

    config = heligear.load_config("configs/baseline.toml")
    config.set("operating.speed_rpm", 3000)
    result = heligear.simulate(config)
    result.acceleration["torsional"]          # m/s^2, numpy float64
    result.summary["torsional_rms_g"]         # the CLI's summary.csv row
    study = heligear.sweep(config, {"pitch_error.scale": [0, 1, 3, 5]})
    study["torsional_mesh1_g"]                # one value per case, in g
    study[0], list(study)                     # rows as dicts; study.columns: names
    heligear.estimate(calibration, measured_g=0.05)   # the CLI's estimate
    heligear.report(config)                   # the paper's claims, report.json

Per-tooth pitch deviations (``[pitch_error]`` ``pinion_single_pitch_um`` and
the like, lists or 1-D numpy arrays, or CSV files beside the config) add the
shaft orders to the summary (``SHAFT_METRICS``) and per tooth pair contact
shares (``Result.pair_contact_fractions``).

Run folders of the command line (CSV or ``--format parquet``) read back as
pandas or polars frames or pyarrow tables with ``heligear.read_run(path,
"summary" | "timeseries" | "spectrum" | "poincare")``.

``heligear.distributed.sweep`` and ``heligear.distributed.monte_carlo`` run a
study on a Dask cluster in chunks of cases, with the Sweep a local run gives
(``pip install heligear[dask]``).

Units are SI inside; config keys carry their unit in the name (``speed_rpm``,
``backlash_um``). Simulations and sweeps release the GIL.
"""

from heligear._heligear import (
    CHANNELS,
    METRICS,
    SHAFT_METRICS,
    STATE_COLUMNS,
    Config,
    ConfigError,
    HeligearError,
    HeligearWarning,
    IntegrationError,
    MemoryLimitError,
    Result,
    Sweep,
    __version__,
    estimate,
    load_config,
    modes,
    params,
    report,
    simulate,
    sweep,
)
from heligear._runs import read_run

from heligear import distributed  # dask is imported only when it is used

__all__ = [
    "CHANNELS",
    "METRICS",
    "SHAFT_METRICS",
    "STATE_COLUMNS",
    "Config",
    "ConfigError",
    "HeligearError",
    "HeligearWarning",
    "IntegrationError",
    "MemoryLimitError",
    "Result",
    "Sweep",
    "__version__",
    "distributed",
    "estimate",
    "load_config",
    "modes",
    "params",
    "read_run",
    "report",
    "simulate",
    "sweep",
]
