"""The optimal-gait commands: ``bike-pin optimize propulsion ...`` and ``bike-pin optimize-docs``.

:func:`cmd_optimize` and :func:`cmd_optimize_docs`.

A thin layer: the flags of the problem are built from the fields of
:class:`bike_pin.studies.optimal_gait.OptimizeSettings` (range, unit, help: one check for the
CLI and the API); the commands call :func:`bike_pin.studies.optimal_gait.optimize_propulsion`
and print, and the docs page is :func:`bike_pin.reports.optimal_gait.write_optimal_gait_page`.
"""
from __future__ import annotations

import json
import sys

from ...util.ranges import WORKERS_MAX, in_range, number
from ..status import EXIT_EVENT, EXIT_FAILED, EXIT_OK

#: Keys of the ``--json`` summary that the CLI promises (issue 12), in order.
JSON_KEYS = ("solver_status", "proof_status", "iterations", "wall_s", "optimal_speed", "simulated_speed",
             "tracking_error_max", "peak_tau_delta", "peak_tau_rho", "best_sinusoid_speed")


def optimize_exit_status(summary: dict) -> int:
    """The exit status of ``bike-pin optimize`` (the README's statuses).

    0 when IPOPT converged and the proof by simulation finished, 1 when the proof did not finish,
    3 when the solver failed.
    """
    if not summary.get("solver_success"):
        return EXIT_FAILED
    return EXIT_OK if summary.get("proof_status") == "finished" else EXIT_EVENT


def friction_lines(summary: dict) -> list[str]:
    """The plain output's lines on the resistance and the friction the optimum needs (rear, front)."""
    res = summary.get("resistance") or {}
    out = [f"resistance: {res.get('set')} (rolling {res.get('rolling_coefficient')}, drag area "
           f"{res.get('drag_area')} m^2)", f"friction limit: {summary.get('friction')}"]
    for label, key in (("optimizer", "nlp_friction"), ("simulated", "simulated_friction_run")):
        f = summary.get(key)
        if f:
            pu, mn = f["peak_utilization"], f["min_normal_force"]
            out.append(f"{label} peak friction utilization: rear {pu['rear']:.4f}, front {pu['front']:.4f}; "
                       f"least normal force: rear {mn['rear']:.1f} N, front {mn['front']:.1f} N")
    nf = summary.get("nlp_friction") or {}
    if summary.get("friction") is not None and "points_over_friction" in nf:
        out.append(f"collocation points over the friction limit: {nf['points_over_friction']} of {nf['points']}")
    fp = nf.get("friction_points")
    if fp:
        out.append(f"constrained points (collocation and {fp['per_gap']} per gap between) over the friction limit: "
                   f"{fp['points_over_friction']} of {fp['points']}, peak utilization rear "
                   f"{fp['peak_utilization']['rear']:.4f}, front {fp['peak_utilization']['front']:.4f}")
    return out


def add_arguments(sp, params_arg) -> None:
    """The arguments of ``bike-pin optimize propulsion``; ``params_arg(sp)`` adds the CLI's ``--params`` group.

    One flag per field of :class:`~bike_pin.studies.optimal_gait.OptimizeSettings`, checked at
    parsing against the field's own range (not given: the field's default); the warm-start gait's
    amplitude and frequency take the propulsion scenario's ranges.
    """
    from ...scenarios.options import PropulsionOptions
    from ...studies.optimal_gait.settings import EVERY_RANGE, OptimizeSettings  # light: no model, no CasADi

    params_arg(sp)
    defaults = OptimizeSettings.defaults()
    for name, spec in OptimizeSettings.specs().items():
        if spec.kind == "text":  # --resistance none|road|FILE.toml, checked by the settings
            sp.add_argument(spec.flag, default=None, help=f"{spec.help}; default: the parameter set's own")
        else:
            sp.add_argument(spec.flag, type=spec.argparse_type(), default=None, help=spec.help_text(defaults[name]))
    for name, what in (("amplitude", "warm-start sinusoid amplitude [rad]"),
                       ("frequency", "warm-start sinusoid frequency [Hz]")):
        o = PropulsionOptions.spec(name)
        sp.add_argument(o.flag, type=o.argparse_type(), default=None, help=f"{what}; valid: {o.range_text()}")
    sp.add_argument("--seed-gait", action="store_true",
                    help="warm-start from and compare with the seed's sinusoid instead of the best stabilized "
                         "sinusoid of an amplitude x frequency gait-map sweep (the default unless "
                         "--amplitude/--frequency are given)")
    sweep_arguments(sp)
    sp.add_argument("--every", type=in_range(EVERY_RANGE), default=10,
                    help=f"IPOPT iterations per progress line (default %(default)s); valid: {EVERY_RANGE.text()}")
    sp.add_argument("--out", help="directory for the results (optimal_run.npz replayable with `bike-pin view`)")
    sp.add_argument("--plot", help="write a PNG of the optimal gait beside the sinusoid")
    sp.add_argument("--html", help="write a self-contained replay HTML of the simulated optimum")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    sp.add_argument("--quiet", action="store_true", help="no progress lines")


def sweep_arguments(sp) -> None:
    """``--sweep-dir``, ``--workers``: the sinusoid sweep of the comparison."""
    sp.add_argument("--sweep-dir", default=None,
                    help="sweep directory of the sinusoid comparison, resumed and reused (e.g. the one of "
                         "`bike-pin gait-maps`: its rows of the same problem join the comparison); default: a "
                         "temporary directory")
    sp.add_argument("--workers", type=number(0, WORKERS_MAX, integer=True), default=None,
                    help="Dask workers of the sinusoid sweep (default: one per core; 0: in this process); "
                         f"valid: 0 to {WORKERS_MAX}")


def cmd_optimize(args) -> int:
    from ...reports.optimal_gait import plot_gait
    from ...studies.optimal_gait import optimize_propulsion
    from ...studies.optimal_gait.settings import OptimizeSettings

    settings = OptimizeSettings.from_mapping({name: getattr(args, name) for name in OptimizeSettings.specs()})
    gait = {k: getattr(args, k) for k in ("amplitude", "frequency") if getattr(args, k) is not None}

    def log(line):
        if not args.quiet:
            print(line, file=sys.stderr, flush=True)

    search = not gait and not args.seed_gait
    og = optimize_propulsion(args.params, settings, gait=gait or None, search=search, log=log, every=args.every,
                             sweep_dir=args.sweep_dir, workers=args.workers)
    summary = og.summary()
    if args.out:
        summary["files"] = og.save(args.out)
    if og.replay is None and (args.plot or args.html):
        log(f"no simulated optimum to plot or replay: {summary['replay'].get('message')}")
    if args.plot and og.replay is not None:
        plot_gait(og, args.plot)
        summary["plot"] = str(args.plot)
    if args.html and og.replay is not None:
        from ...replay import export_html

        export_html(og.replay, args.html)
        summary["html"] = str(args.html)
    if args.json:
        head = {k: summary.get(k) for k in JSON_KEYS if k in summary}
        from ...util.jsonable import to_jsonable

        print(json.dumps(to_jsonable({**head, **summary}, nonfinite="none")))
    else:
        for k in JSON_KEYS + ("margin_over_sinusoid",):
            if k in summary:
                print(f"{k}: {summary[k]}")
        for line in friction_lines(summary):
            print(line)
    return optimize_exit_status(summary)


def cmd_optimize_docs(args) -> int:
    """Write ``optimal_gait.md`` and its figures (:func:`bike_pin.reports.optimal_gait.write_optimal_gait_page`)."""
    from ...reports.optimal_gait import write_optimal_gait_page

    page = write_optimal_gait_page(args.out, args.nodes, sweep_dir=getattr(args, "sweep_dir", None),
                                   workers=getattr(args, "workers", None))
    print(f"wrote {page}")
    return 0
