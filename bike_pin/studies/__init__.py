"""Studies over many runs: sweeps on Dask, gait maps, gait optimization.

Each study lives in its own module and consumes the layers below it (model, dynamics,
controllers, scenarios); nothing below imports a study.  Re-exports only (the sweep's;
the optimizer is :mod:`bike_pin.studies.optimize`).
"""
from .sweep import (ModelCache, SweepError, SweepStore, latin_hypercube, load_table, parse_grid, parse_ranges,
                    scenario_options, sweep)
