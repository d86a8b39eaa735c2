"""``bike-pin optimize cruise``: the optimal periodic gait (:func:`bike_pin.studies.optimal_gait.optimize_cruise`).

A thin layer: one flag per field of :class:`bike_pin.studies.optimal_gait.CruiseSettings` (range,
unit and help written once, for the CLI and the API), then the study, then the output.
"""
from __future__ import annotations

import json
import sys

from ..status import EXIT_EVENT, EXIT_FAILED, EXIT_OK


def cruise_exit_status(summary: dict) -> int:
    """0 when IPOPT converged and the proof by simulation holds, 1 when the proof fails, 3 when the solver fails."""
    if not summary.get("solver_success"):
        return EXIT_FAILED
    return EXIT_OK if summary.get("proof_holds") else EXIT_EVENT


def add_cruise_arguments(sp, params_arg) -> None:
    """The arguments of ``bike-pin optimize cruise``; ``params_arg(sp)`` adds the CLI's ``--params`` group."""
    from ...studies.optimal_gait.cruise_settings import CruiseSettings  # light: no model, no CasADi

    params_arg(sp)
    defaults = CruiseSettings.defaults()
    for name, spec in CruiseSettings.specs().items():
        kind = str if spec.kind == "text" else spec.argparse_type()
        sp.add_argument(spec.flag, type=kind, default=None, help=spec.help_text(defaults[name]))
    sp.add_argument("--no-sinusoid", action="store_true",
                    help="skip the best-sinusoid problem (the comparison and the warm start)")
    sp.add_argument("--out", help="directory for the results (cruise_run.npz replayable with `bike-pin view`)")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    sp.add_argument("--quiet", action="store_true", help="no progress lines")


def cmd_optimize_cruise(args) -> int:
    from ...studies.optimal_gait import CRUISE_JSON_KEYS, CruiseSettings, optimize_cruise
    from ...util.jsonable import to_jsonable

    given = {name: getattr(args, name) for name in CruiseSettings.specs() if getattr(args, name) is not None}
    settings = CruiseSettings.from_mapping(given)

    def log(line):
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    oc = optimize_cruise(args.params, settings, sinusoid=not args.no_sinusoid, log=log)
    summary = oc.summary()
    if args.out:
        summary["files"] = oc.save(args.out)
    if args.json:
        print(json.dumps(to_jsonable(summary, nonfinite="none")))
    else:
        for k in CRUISE_JSON_KEYS + ("proof_status", "proof_holds"):
            v = summary.get(k)
            if k == "best_sinusoid" and v is not None:
                v = {x: v.get(x) for x in ("period", "amplitude", "mean_speed", "mean_positive_power", "power_saved")}
            print(f"{k}: {v}")
    return cruise_exit_status(summary)


__all__ = ["add_cruise_arguments", "cmd_optimize_cruise", "cruise_exit_status"]
