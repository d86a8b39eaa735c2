"""Studies over many runs: sweeps on Dask, gait maps.  They consume scenarios, never the reverse.

Re-exports only.
"""
from .sweep import (ModelCache, SweepError, SweepStore, latin_hypercube, load_table, parse_grid, parse_ranges,
                    scenario_options, sweep)
