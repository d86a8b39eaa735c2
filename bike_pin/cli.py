"""Command-line interface: ``bike-pin`` / ``python -m bike_pin``.

A thin layer over the library: it parses, calls, and prints (JSON with
``--json``).  Bad input gives one line on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path
from typing import List, Optional

import numpy as np

EXIT_USAGE = 2


class CLIError(ValueError):
    """Bad command-line input."""


def _finite_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"must be finite: {text!r}")
    return v


def parse_speeds(text: str) -> np.ndarray:
    """``A:B:STEP`` (inclusive grid) or a single value ``V`` -> speeds [m/s]."""
    parts = text.split(":")
    try:
        vals = [float(p) for p in parts]
    except ValueError:
        raise CLIError(f"--speeds must be A:B:STEP or a number, got {text!r}") from None
    if not all(math.isfinite(v) for v in vals):
        raise CLIError(f"--speeds must be finite, got {text!r}")
    if len(vals) == 1:
        return np.array(vals)
    if len(vals) != 3:
        raise CLIError(f"--speeds must be A:B:STEP or a number, got {text!r}")
    a, b, step = vals
    if step <= 0 or b < a:
        raise CLIError(f"--speeds needs A <= B and STEP > 0, got {text!r}")
    n = int(round((b - a) / step)) + 1
    if n > 1_000_001:
        raise CLIError(f"--speeds grid has {n} points; at most 1000001")
    return np.linspace(a, a + (n - 1) * step, n)


def _eig_pairs(ev) -> list:
    return [[float(e.real), float(e.imag)] for e in ev]


def _dump(obj) -> str:
    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, (np.floating, np.integer)):
            return o.item()
        raise TypeError(type(o).__name__)

    return json.dumps(obj, default=default)


# ---------------------------------------------------------------------------
def cmd_linearize(args) -> int:
    from .linear import linearize
    from .model import build_model

    model = build_model(args.params)
    lin = linearize(model, args.speed)
    out = {"params": model.params.name, "speed": args.speed, "coordinates": list(lin.names),
           "M": lin.M, "C1": lin.C1, "K0": lin.K0, "K2": lin.K2, "B": lin.B,
           "eigenvalues": _eig_pairs(lin.eigenvalues(args.speed))}
    if args.json:
        print(_dump(out))
    else:
        np.set_printoptions(precision=6, suppress=True, linewidth=120)
        print(f"linear model of {model.params.name!r} at v = {args.speed} m/s, q = {lin.names}")
        for k in ("M", "C1", "K0", "K2", "B"):
            print(f"{k} =\n{getattr(lin, k)}")
        print("eigenvalues:", np.round(lin.eigenvalues(args.speed), 6))
    return 0


def cmd_stability(args) -> int:
    from .analysis import stability_analysis

    speeds = parse_speeds(args.speeds)
    res = stability_analysis(args.params, speeds, controller=args.controller)
    if args.plot:
        from .plots import plot_eigenvalues

        plot_eigenvalues(res, args.plot)
    out = {"params": res["params"], "controller": res["controller"], "speeds": speeds,
           "eigenvalues": [_eig_pairs(ev) for ev in res["eigenvalues"]],
           "stable_intervals": res["stable_intervals"], "excluded_modes": res["excluded_modes"]}
    if args.json:
        print(_dump(out))
    else:
        print(f"{res['params']}, controller {res['controller']}: {len(speeds)} speeds "
              f"from {speeds[0]:g} to {speeds[-1]:g} m/s")
        print(f"({res['excluded_modes']})")
        if not res["stable_intervals"]:
            print("no stable interval in this range")
        for lo, hi in res["stable_intervals"]:
            lo_s = f"from the start of the range ({speeds[0]:g} m/s)" if lo is None else f"from {lo:.10f} m/s"
            hi_s = f"to the end of the range ({speeds[-1]:g} m/s)" if hi is None else f"to {hi:.10f} m/s"
            print(f"stable {lo_s} {hi_s}")
        if args.plot:
            print(f"plot written to {args.plot}")
    return 0


def _progress_bar(enabled: bool):
    if not enabled:
        return None
    import time

    start = time.perf_counter()
    state = {"last": 0.0, "shown": False}

    def cb(t, t_end):
        now = time.perf_counter()
        if now - start < 1.0 or now - state["last"] < 0.1:
            return
        state["last"] = now
        state["shown"] = True
        frac = min(max(t / t_end, 0.0), 1.0) if t_end > 0 else 1.0
        n = int(30 * frac)
        sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] t = {t:7.3f} / {t_end:g} s  ({now - start:5.1f} s)")
        sys.stderr.flush()

    def done():
        if state["shown"]:
            sys.stderr.write("\n")
            sys.stderr.flush()

    cb.done = done
    return cb


def cmd_simulate(args) -> int:
    from . import scenarios

    show = not args.quiet and sys.stderr.isatty()
    progress = _progress_bar(show)
    opts = {k: getattr(args, k) for k in scenarios.option_names() if getattr(args, k, None) is not None}
    try:
        result, summary = scenarios.run(args.scenario, args.params, progress=progress, **opts)
    finally:
        if progress is not None:
            progress.done()
    if args.out:
        result.save(args.out)
        summary["out"] = str(args.out)
    if args.plot:
        from .plots import plot_run

        plot_run(result, args.plot)
        summary["plot"] = str(args.plot)
    if getattr(args, "html", None):
        from .replay import export_html

        export_html(result, args.html)
        summary["html"] = str(args.html)
    if args.json:
        print(_dump(summary))
    else:
        for k, v in summary.items():
            if k in ("final", "max_abs"):
                v = ", ".join(f"{n}={x:.6g}" for n, x in v.items())
            print(f"{k}: {v}")
    return 0 if result.status in ("finished",) or not args.strict else 1


def cmd_urdf(args) -> int:
    from .params import resolve_params
    from .urdf import urdf_string

    text = urdf_string(resolve_params(args.params))
    if args.out:
        from .simulate import atomic_write

        atomic_write(args.out, lambda f: f.write(text.encode()))
        print(f"URDF written to {args.out}")
    else:
        sys.stdout.write(text)
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    return run_demo(args.out, quiet=args.quiet)


def cmd_view(args) -> int:
    from .replay import view

    return view(args)


def cmd_sensitivity(args) -> int:
    from .sensitivity import markdown_table, sensitivity_table

    def progress(i, n):
        if not args.quiet and sys.stderr.isatty():
            sys.stderr.write(f"\r{i}/{n} runs")
            sys.stderr.flush()

    rows = sensitivity_table(args.params, progress=progress)
    if not args.quiet and sys.stderr.isatty():
        sys.stderr.write("\n")
    if args.json:
        print(_dump({"params": args.params, "rows": rows}))
    else:
        print(markdown_table(rows))
    return 0


def cmd_reproduce(args) -> int:
    from .reproduce import reproduce

    return reproduce(args.out, quiet=args.quiet, readme=args.readme)


def _uses_backend(cmd):
    """Run ``cmd(args)`` with ``--backend`` as the default backend of every model it builds."""
    import functools
    import os

    from .model import BACKEND_ENV

    @functools.wraps(cmd)
    def run(args):
        backend = getattr(args, "backend", None)
        if backend is None:
            return cmd(args)
        old = os.environ.get(BACKEND_ENV)
        os.environ[BACKEND_ENV] = backend
        try:
            return cmd(args)
        finally:
            if old is None:
                os.environ.pop(BACKEND_ENV, None)
            else:
                os.environ[BACKEND_ENV] = old

    return run


def _backend_arg(sp) -> None:
    from .model import BACKENDS

    sp.add_argument("--backend", choices=BACKENDS, default=None,
                    help="dynamics backend (default: compiled where it can be built, else numpy; "
                         "or $BIKE_PIN_BACKEND)")


# ---------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="bike-pin",
        description="bike_pin: a bicycle with a leaning rider, propelled by steering alone "
                    "(after 'Biking Without Pedaling').")
    sub = p.add_subparsers(dest="command", required=True)

    def params_arg(sp, default="seed"):
        sp.add_argument("--params", default=default,
                        help="preset name (seed, meijaard2007) or TOML file (default: %(default)s)")

    sp = sub.add_parser("linearize", help="Eq. 10 matrices about upright motion at one speed")
    params_arg(sp)
    sp.add_argument("--speed", type=_finite_float, default=0.0, help="forward speed [m/s]")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_linearize))

    sp = sub.add_parser("stability", help="eigenvalues against speed and stable intervals")
    params_arg(sp)
    sp.add_argument("--speeds", default="0:10:0.01", help="A:B:STEP or one value [m/s]")
    sp.add_argument("--controller", default="open",
                    help="open | io-phi-rho | io-phi-delta | io-rho | pole-placement")
    sp.add_argument("--plot", help="write a PNG of real/imaginary parts against speed")
    sp.add_argument("--json", action="store_true")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_stability))

    sp = sub.add_parser("simulate", help="run a scenario (free, propulsion, circle, lane-change)")
    sp.add_argument("scenario", help="free | propulsion | circle | lane-change")
    params_arg(sp, default=None)
    from . import scenarios

    scenarios.add_arguments(sp, _finite_float)
    sp.add_argument("--out", help="save the run (.npz)")
    sp.add_argument("--plot", help="write a PNG of the run")
    sp.add_argument("--html", help="write a self-contained replay HTML file")
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.add_argument("--strict", action="store_true", help="exit 1 unless the run finished")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_simulate))

    sp = sub.add_parser("urdf", help="print or write the URDF of a parameter set")
    params_arg(sp)
    sp.add_argument("--out", help="file to write")
    sp.set_defaults(func=cmd_urdf)

    sp = sub.add_parser("view", help="replay a saved run in the browser (meshcat) or export HTML")
    sp.add_argument("run", help="a .npz written by `simulate --out`")
    sp.add_argument("--html", help="write a self-contained HTML file instead of serving")
    sp.add_argument("--speed", type=_finite_float, default=1.0, help="playback speed factor")
    sp.add_argument("--fps", type=_finite_float, default=None, help="animation frame rate")
    sp.add_argument("--wait", action="store_true",
                    help="wait for a browser without limit, then keep serving until Ctrl-C")
    sp.add_argument("--timeout", type=_finite_float, default=60.0,
                    help="without --wait: stop if no browser connects within this time [s] (default: %(default)s)")
    sp.add_argument("--open", action="store_true", help="open the URL in a web browser")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_view))

    sp = sub.add_parser("demo", help="the main job: propulsion from rest, figure, saved run, replay")
    sp.add_argument("--out", default="out/demo", help="output directory")
    sp.add_argument("--quiet", action="store_true")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_demo))

    sp = sub.add_parser("sensitivity", help="propulsion outcome, one gait setting varied at a time")
    params_arg(sp)
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--quiet", action="store_true")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_sensitivity))

    sp = sub.add_parser("optimize", help="optimal steering gait (trajectory optimization, IPOPT), proved by simulation")
    from .studies import optimize_cli

    optimize_cli.add_arguments(sp, params_arg, _finite_float)
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(optimize_cli.cmd_optimize))

    sp = sub.add_parser("optimize-docs", help="regenerate docs/optimal_gait.md (two torque-limit settings)")
    sp.add_argument("--out", default="docs", help="output directory")
    sp.add_argument("--nodes", type=int, default=300, help="collocation intervals")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(optimize_cli.cmd_optimize_docs))

    sp = sub.add_parser("reproduce", help="regenerate the seed's figures and docs/reproduction.md")
    sp.add_argument("--out", default="docs", help="output directory")
    sp.add_argument("--readme", help="also refresh the validation table of this README")
    sp.add_argument("--quiet", action="store_true")
    _backend_arg(sp)
    sp.set_defaults(func=_uses_backend(cmd_reproduce))
    return p


def main(argv: Optional[List[str]] = None) -> int:
    import matplotlib

    matplotlib.use("Agg")
    parser = build_parser()
    args = parser.parse_args(argv)
    from .params import InertiaWarning

    warnings.simplefilter("ignore", InertiaWarning)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("bike-pin: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # the reader went away (e.g. `| head`): stop quietly, as Unix tools do
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ValueError, KeyError, OSError, ImportError) as exc:
        msg = str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)
        print(f"bike-pin: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
