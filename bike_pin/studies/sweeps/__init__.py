"""Sweeps of a scenario over its options and parameter sets, on Dask distributed.

A sweep is the product of parameter sets and settings (a grid, or seeded Latin-hypercube
samples); each point is one scenario run, keyed by a stable hash, stored as it finishes and
never computed twice.  The modules, each using only those before it:

* :mod:`~bike_pin.studies.sweeps.options`: :class:`SweepOptions` (where points run, the samples), :class:`SweepError`;
* :mod:`~bike_pin.studies.sweeps.spec`: grids, ranges and Latin-hypercube samples, parsed by the scenario's options;
* :mod:`~bike_pin.studies.sweeps.points`: parameter sets, point keys, the points of a sweep;
* :mod:`~bike_pin.studies.sweeps.rows`: the run of one point and its row (:data:`RESULT_COLUMNS`);
* :mod:`~bike_pin.studies.sweeps.worker`: the worker plugin (:class:`ModelCache`) and its point processes;
* :mod:`~bike_pin.studies.sweeps.point_process`: the child process that runs a worker's points (``python -m``);
* :mod:`~bike_pin.studies.sweeps.store`: the resumable Parquet store (:class:`SweepStore`, :func:`load_table`);
* :mod:`~bike_pin.studies.sweeps.engine`: the local cluster, :func:`run_points` and :func:`sweep`.

Re-exports only, each made on first use (PEP 562): the engine and the workers import Dask,
which the options, the specs and the command line's parser do without.
"""
from __future__ import annotations

from ...util.lazy import lazy_exports

#: Public name -> the submodule that defines it (imported on first access).
_LAZY = {
    **dict.fromkeys(("ENGINE_CONFIG", "run_points", "start_client", "sweep"), "engine"),
    **dict.fromkeys(("MAX_POINTS", "SweepError", "SweepOptions"), "options"),
    **dict.fromkeys(("IMPORT_DECIMALS", "ParamSet", "Point", "make_points", "point_key", "resolve_param_sets"),
                    "points"),
    **dict.fromkeys(("RESULT_COLUMNS", "PointInterrupted", "PointModels", "make_row", "run_point", "worker_name"),
                    "rows"),
    **dict.fromkeys(("check_value", "clean_grid_value", "grid_variations", "latin_hypercube", "lookup_option",
                     "option_default", "parse_grid", "parse_ranges", "scenario_options"), "spec"),
    **dict.fromkeys(("DATASET_DIR", "SweepStore", "load_table"), "store"),
    **dict.fromkeys(("PLUGIN_NAME", "POINT_PROCESS_MODULE", "ModelCache", "PointProcess", "PointProcessDied",
                     "run_on_worker"), "worker"),
}

__all__ = sorted(_LAZY)


__getattr__, __dir__ = lazy_exports(__name__, _LAZY, globals())
