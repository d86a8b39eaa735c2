"""The options of ``bike-pin steady-docs`` (:class:`SteadyGaitsOptions`), light enough for the CLI's parser.

The parser builds the command's flags from these fields, so this module imports nothing heavier
than the options layer: no model, no dynamics, no Dask (the study is :mod:`bike_pin.studies.steady_gaits`).
"""
from __future__ import annotations

from dataclasses import dataclass

from ..backends import BACKENDS
from ..util.options import Options, option
from ..util.ranges import RESOLUTION_RANGE, WORKERS_MAX
from .sweeps.options import SweepError

#: Sweep directory kept between runs (under out/, which git ignores).
DEFAULT_CACHE = "out/steady_gaits_data"


@dataclass(frozen=True)
class SteadyGaitsOptions(Options):
    """The options of the steady-gaits study: the maps' resolution, where the sweeps run and are kept."""

    error = SweepError
    label = "the steady gaits"

    resolution: int = option(5, "grid points per axis of the steady-speed maps", kind="int",
                             low=RESOLUTION_RANGE[0], high=RESOLUTION_RANGE[1])
    workers: int | None = option(None, "worker processes of the local Dask cluster (default: one per core)",
                                    kind="int", low=1, high=WORKERS_MAX)
    scheduler: str | None = option(None, "address of an existing Dask scheduler", kind="text")
    cache: str = option(DEFAULT_CACHE, "sweep directory kept between runs", kind="text")
    backend: str | None = option(None, "dynamics backend of the workers' models (default: theirs)",
                                    kind="choice", choices=BACKENDS)
    small: bool = option(False, "a tiny study (2 x 2 maps, 3 scaling points, two design parameters at two "
                         "values and two amplitudes): to try the command, and the tests'", kind="bool")
    optimal: bool = option(True, "the section of the optimal periodic gait (bike-pin optimize cruise at the maps' "
                           "fastest steady speeds: minutes; --no-optimal skips it)", kind="bool")

    def validate(self) -> None:
        if self.scheduler is not None and self.workers is not None:
            raise self.error("give either --workers or --scheduler, not both")


__all__ = ["DEFAULT_CACHE", "SteadyGaitsOptions"]
