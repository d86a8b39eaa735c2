"""The ``bike-pin`` argument parser: one small function per command, called in order by :func:`build_parser`.

Each ``add_<command>(sp)`` declares a command's arguments on its parser and sets its ``func`` (a ``cmd_*`` of
:mod:`bike_pin.cli.commands`), wrapped so that ``--backend`` holds for every model it builds and,
for the optimizer, so that its outputs are checked before any work.
"""
from __future__ import annotations

import argparse
import functools
import os
import re

from ..util.files import Outputs
from ..util.ranges import NODES_RANGE, SPEED_LIMIT, number
from .common import checked_png
from .options import add_options_arguments, add_scenario_arguments
from .status import EXIT_USAGE


class _Parser(argparse.ArgumentParser):
    """argparse with its errors on ONE line of stderr (exit 2), as every other bad input.

    Negative numbers in exponent notation (``--atol -1e-9``) are values, not options.
    """

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        # also a negative first bound of a range, as in --ylim -10:5 or --speeds -1:1:0.5
        number = r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?"
        self._negative_number_matcher = re.compile(rf"^-{number}(:-?{number})*$")

    def error(self, message):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} -h)\n")


# ---------------------------------------------------------------------------
# arguments and wrappers several commands share
def params_arg(sp, default="seed") -> None:
    """``--params`` (preset, TOML file or ``bicycleparameters:NAME[+RIDER]``), ``--bp-data``, ``--lean-rider``."""
    from ..scenarios import DEFAULT_PARAMS

    shown = default if default is not None else "per scenario: " + ", ".join(
        f"{k} {v}" for k, v in DEFAULT_PARAMS.items())
    sp.add_argument("--params", default=default,
                    help="preset name (seed, meijaard2007), TOML file, or bicycleparameters:NAME[+RIDER] "
                         f"(a bicycle shipped with bicycleparameters, or of --bp-data) (default: {shown})")
    sp.add_argument("--bp-data", metavar="DIR", default=None,
                    help="bicycleparameters data directory (bicycles/NAME/RawData, riders/RIDER/RawData) "
                         "for --params bicycleparameters:NAME+RIDER")
    sp.add_argument("--lean-rider", action="store_true",
                    help="with a bicycleparameters rider: split it at the hips, upper body on a lean hinge")


def bp_args(sp, option) -> None:
    """``--bp-data`` and ``--lean-rider`` for the ``bicycleparameters:`` specs of ``option``."""
    sp.add_argument("--bp-data", metavar="DIR", default=None,
                    help=f"bicycleparameters data directory for {option} bicycleparameters:NAME+RIDER")
    sp.add_argument("--lean-rider", action="store_true",
                    help=f"with a bicycleparameters rider in {option}: split it at the hips, upper body on "
                         "a lean hinge")


def backend_arg(sp) -> None:
    """``--backend``: the dynamics backend of every model the command builds."""
    from ..backends import BACKENDS

    sp.add_argument("--backend", choices=BACKENDS, default=None,
                    help="dynamics backend (default: compiled where it can be built, else numpy; "
                         "or $BIKE_PIN_BACKEND)")


def uses_backend(cmd):
    """Run ``cmd(args)`` with ``--backend`` as the default backend of every model it builds."""
    from ..backends import BACKEND_ENV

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


def checked_outputs(cmd):
    """Check ``--out`` (a directory), ``--plot`` (a PNG) and ``--html`` before ``cmd(args)`` does any work."""

    @functools.wraps(cmd)
    def run(args):
        outputs = Outputs()
        if getattr(args, "out", None) is not None:  # '' is an error, never "no output"
            outputs.directory(args.out, "--out")
        outputs.check(checked_png(getattr(args, "plot", None), "--plot"), "--plot")
        outputs.check(getattr(args, "html", None), "--html")
        return cmd(args)

    return run


# ---------------------------------------------------------------------------
# one function per command, in the order of `bike-pin -h`
def add_linearize(sp) -> None:
    from .commands.model import cmd_linearize

    params_arg(sp)
    sp.add_argument("--speed", type=number(-SPEED_LIMIT, SPEED_LIMIT, unit="m/s"), default=0.0,
                    help=f"forward speed [m/s], within +-{SPEED_LIMIT:g} (default: %(default)s)")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_linearize))


def add_stability(sp) -> None:
    from .commands.model import cmd_stability

    params_arg(sp)
    sp.add_argument("--speeds", default="0:10:0.01",
                    help=f"A:B:STEP or one value [m/s], within +-{SPEED_LIMIT:g}, at most 1000001 points "
                         "(default: %(default)s)")
    sp.add_argument("--controller", default="open",
                    help="open | io-phi-rho | io-phi-delta | io-rho | pole-placement")
    sp.add_argument("--plot", help="write a PNG of real/imaginary parts against speed (its directory must exist)")
    sp.add_argument("--ylim", metavar="LO:HI", default=None,
                    help="real-part range of --plot [1/s] (default: around the weave and capsize crossings)")
    sp.add_argument("--json", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_stability))


def add_simulate(sp) -> None:
    from .commands.simulate import cmd_simulate

    sp.add_argument("scenario", help="free | propulsion | circle | lane-change | cruise")
    params_arg(sp, default=None)
    add_scenario_arguments(sp)
    sp.add_argument("--out", help="save the run (.npz; its directory must exist)")
    sp.add_argument("--plot", help="write a PNG of the run")
    sp.add_argument("--html", help="write a self-contained replay HTML file")
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    sp.add_argument("--strict", action="store_true",
                    help="kept for old scripts: the exit status always tells how the run ended "
                         "(0 finished, 1 fell or another event, 3 failed, 130/143 interrupted)")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_simulate))


def add_urdf(sp) -> None:
    from .commands.model import cmd_urdf

    params_arg(sp)
    sp.add_argument("--out", help="file to write")
    sp.set_defaults(func=cmd_urdf)


def add_view(sp) -> None:
    from ..replay.limits import FPS_RANGE, MAX_FRAMES, SPEED_RANGE, TIMEOUT_RANGE
    from .commands.view import cmd_view

    sp.add_argument("run", help="a .npz written by `simulate --out`")
    sp.add_argument("--html", help="write a self-contained HTML file instead of serving")
    sp.add_argument("--speed", type=number(*SPEED_RANGE), default=1.0,
                    help=f"playback speed factor, {SPEED_RANGE[0]:g} to {SPEED_RANGE[1]:g} (default: %(default)s)")
    sp.add_argument("--fps", type=number(*FPS_RANGE, unit="1/s"), default=None,
                    help=f"key frames per second of playback, {FPS_RANGE[0]:g} to {FPS_RANGE[1]:g} (default: "
                         f"enough for the wheel spin); at most {MAX_FRAMES} frames in all")
    sp.add_argument("--wait", action="store_true",
                    help="wait for a browser without limit, then keep serving until Ctrl-C")
    sp.add_argument("--timeout", type=number(*TIMEOUT_RANGE, low_open=True, unit="s"), default=None,
                    help="live viewer without --wait: stop if no browser connects within this time [s], "
                         f"> 0 and <= {TIMEOUT_RANGE[1]:g} (default: 60)")
    sp.add_argument("--open", action="store_true", help="open the URL in a web browser")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_view))


def add_demo(sp) -> None:
    from .commands.demo import cmd_demo

    sp.add_argument("--out", default="out/demo", help="output directory, created if missing (default: %(default)s)")
    sp.add_argument("--quiet", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_demo))


def add_sensitivity(sp) -> None:
    from .commands.studies import cmd_sensitivity

    params_arg(sp)
    sp.add_argument("--json", action="store_true")
    sp.add_argument("--quiet", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_sensitivity))


def add_sweep(sp) -> None:
    from ..studies.sweeps.options import SweepOptions
    from .commands.studies import cmd_sweep

    sp.add_argument("scenario", help="free | propulsion | circle | lane-change | cruise")
    sp.add_argument("--params", action="append",
                    help="parameter set (preset, TOML file or bicycleparameters:NAME[+RIDER]); repeat for several "
                         "(default: the scenario's)")
    bp_args(sp, "--params")
    sp.add_argument("--grid", action="append", default=[], metavar="NAME=A:B:STEP",
                    help="sweep an option over an inclusive grid (or NAME=V1,V2,...); repeat for a product. NAME "
                         "may also be a design parameter of the bicycle and rider: trail, head_angle, "
                         "rider.mass, rider.lean_inertia, wheels.inertia_scale, rear_wheel.inertia_axial, ... "
                         "(bike_pin.params.design)")
    sp.add_argument("--range", action="append", default=[], metavar="NAME=A:B",
                    help="sample an option within [A, B]; repeat for more dimensions")
    # the sweep's own settings: the fields of SweepOptions (their ranges, units, help and defaults)
    add_options_arguments(sp, SweepOptions, ("samples", "seed", "workers", "scheduler", "isolate"))
    sp.add_argument("--out", required=True,
                    help="sweep directory (Parquet dataset DIR/points; resumable), created if missing")
    sp.add_argument("--plot", help="write a gait map (PNG; its directory must exist) over the first two swept "
                                   "settings; with several --params, one per parameter set (NAME-PARAMS.png)")
    sp.add_argument("--json", action="store_true",
                    help="one JSON object: points, computed, resumed, not_finished (by status in "
                         "not_finished_by_status), failed (integration failures), wall_s, table")
    sp.add_argument("--quiet", action="store_true", help="no progress bar")
    add_scenario_arguments(sp)
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_sweep), resolves_own_params=True)


def add_gait_maps(sp) -> None:
    from ..studies.gait_map_options import GaitMapsOptions
    from .commands.studies import cmd_gait_maps

    sp.add_argument("--out", default="docs", help="output directory, created if missing (default: %(default)s)")
    # the maps' own settings: the fields of GaitMapsOptions (their ranges, units, help and defaults)
    add_options_arguments(sp, GaitMapsOptions, ("resolution", "workers", "scheduler", "cache"))
    sp.add_argument("--real-params", default=None,
                    help="parameter set of the real bicycle with a leaning rider (preset, TOML file or "
                         "bicycleparameters:NAME+RIDER with --bp-data DIR --lean-rider)")
    bp_args(sp, "--real-params")
    sp.add_argument("--quiet", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_gait_maps), resolves_own_params=True)


def add_steady_docs(sp) -> None:
    from ..studies.steady_gait_options import SteadyGaitsOptions
    from .commands.studies import cmd_steady_docs

    sp.add_argument("--out", default="docs", help="output directory, created if missing (default: %(default)s)")
    # the study's own settings: the fields of SteadyGaitsOptions (their ranges, units, help and defaults)
    add_options_arguments(sp, SteadyGaitsOptions, ("resolution", "workers", "scheduler", "cache", "small",
                                                     "optimal"))
    sp.add_argument("--real-params", default=None,
                    help="parameter set of the real bicycle with a leaning rider (preset, TOML file or "
                         "bicycleparameters:NAME+RIDER with --bp-data DIR --lean-rider)")
    bp_args(sp, "--real-params")
    sp.add_argument("--quiet", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_steady_docs), resolves_own_params=True)


def add_compare_bicycles(sp) -> None:
    from .commands.reports import cmd_compare_bicycles

    sp.add_argument("--out", default=None,
                    help="write DIR/bicycles.md (e.g. --out docs; DIR created if missing); else print it")
    sp.add_argument("--json", action="store_true")
    sp.set_defaults(func=cmd_compare_bicycles)


def add_optimize(sp) -> None:
    from .commands import optimize as optimize_cmd
    from .commands import optimize_cruise as optimize_cruise_cmd

    problems = sp.add_subparsers(dest="scenario", metavar="{propulsion,cruise}", required=True)
    pp = problems.add_parser("propulsion", help="the fastest gait from the propulsion scenario's initial state")
    optimize_cmd.add_arguments(pp, params_arg)
    backend_arg(pp)
    pp.set_defaults(func=uses_backend(checked_outputs(optimize_cmd.cmd_optimize)))
    pc = problems.add_parser("cruise", help="the optimal periodic gait: least power at a mean speed (--speed) or "
                                            "highest speed at a power (--max-power), on the road resistance")
    optimize_cruise_cmd.add_cruise_arguments(pc, params_arg)
    backend_arg(pc)
    pc.set_defaults(func=uses_backend(checked_outputs(optimize_cruise_cmd.cmd_optimize_cruise)))


def add_optimize_docs(sp) -> None:
    from .commands import optimize as optimize_cmd

    sp.add_argument("--out", default="docs", help="output directory, created if missing (default: %(default)s)")
    sp.add_argument("--nodes", type=number(*NODES_RANGE, integer=True), default=300,
                    help=f"collocation intervals, {NODES_RANGE[0]} to {NODES_RANGE[1]} (default: %(default)s); "
                         f"valid: {NODES_RANGE[0]} to {NODES_RANGE[1]}")
    optimize_cmd.sweep_arguments(sp)
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(checked_outputs(optimize_cmd.cmd_optimize_docs)))


def add_reproduce(sp) -> None:
    from .commands.reports import cmd_reproduce

    sp.add_argument("--out", default="docs", help="output directory, created if missing (default: %(default)s)")
    sp.add_argument("--readme", help="also refresh the validation table of this existing README "
                                     "(checked before any work)")
    sp.add_argument("--quiet", action="store_true")
    backend_arg(sp)
    sp.set_defaults(func=uses_backend(cmd_reproduce))


#: The commands of ``bike-pin -h``, in its order: name, the help line ``-h`` lists, and the function that
#: declares its arguments on its parser.
COMMANDS = (
    ("linearize", "Eq. 10 matrices about upright motion at one speed", add_linearize),
    ("stability", "eigenvalues against speed and stable intervals", add_stability),
    ("simulate", "run a scenario (free, propulsion, circle, lane-change, cruise)", add_simulate),
    ("urdf", "print or write the URDF of a parameter set", add_urdf),
    ("view", "replay a saved run in the browser (meshcat) or export HTML", add_view),
    ("demo", "the main job: propulsion from rest, figure, saved run, replay", add_demo),
    ("sensitivity", "propulsion outcome, one gait setting varied at a time", add_sensitivity),
    ("sweep", "run a scenario over a grid or Latin-hypercube samples of its options, on a Dask cluster; "
              "resumable Parquet table", add_sweep),
    ("gait-maps", "regenerate docs/gait_maps.md and its figures (sweeps on Dask)", add_gait_maps),
    ("steady-docs", "regenerate docs/steady_gaits.md and its figures (cruise sweeps on Dask)", add_steady_docs),
    ("compare-bicycles", "every bicycle shipped with bicycleparameters: bike_pin's linear model beside "
                         "its own", add_compare_bicycles),
    ("optimize", "optimal steering gait (trajectory optimization, IPOPT), proved by simulation", add_optimize),
    ("optimize-docs", "regenerate docs/optimal_gait.md (two torque-limit settings)", add_optimize_docs),
    ("reproduce", "regenerate the seed's figures and docs/reproduction.md", add_reproduce),
)
#: The names of the commands, in the order of ``bike-pin -h``.
COMMAND_NAMES = tuple(name for name, _, _ in COMMANDS)


def command_of(argv) -> str | None:
    """The command ``argv`` names (its first word, when a command), else None (``-h``, a typo, nothing)."""
    return argv[0] if argv and argv[0] in COMMAND_NAMES else None


def build_parser(commands=None) -> argparse.ArgumentParser:
    """The parser of ``bike-pin``: every command of :data:`COMMANDS`.

    ``commands`` (names): declare only these commands' arguments, the others by name and help line
    (what ``bike-pin -h`` lists, and what a mistyped command is told); :func:`bike_pin.cli.main`
    passes the one command it runs (none for ``bike-pin -h``), so a process pays for one
    command's flags only.  Default: every command whole.
    """
    p = _Parser(
        prog="bike-pin",
        description="bike_pin: a bicycle with a leaning rider, propelled by steering alone "
                    "(after 'Biking Without Pedaling').")
    sub = p.add_subparsers(dest="command", required=True)
    for name, help_line, add in COMMANDS:
        sp = sub.add_parser(name, help=help_line)
        if commands is None or name in commands:
            add(sp)
    return p
