"""Command-line interface: ``bike-pin`` / ``python -m bike_pin``.

A thin layer over the library: it parses, calls, and prints (JSON with
``--json``).  Bad input gives one line on stderr and exit status 2.
:func:`main` runs one command and turns its errors and signals into exit statuses
(:mod:`bike_pin.cli.status`); the parser is :mod:`bike_pin.cli.parser`, the
commands :mod:`bike_pin.cli.commands`.
"""
from __future__ import annotations

import os
import sys
import warnings

from .common import parse_speeds
from .parser import build_parser, command_of
from .status import EXIT_EVENT, EXIT_FAILED, EXIT_OK, EXIT_SIGINT, EXIT_SIGTERM, EXIT_USAGE, CLIError, exit_status

__all__ = ["EXIT_EVENT", "EXIT_FAILED", "EXIT_OK", "EXIT_SIGINT", "EXIT_SIGTERM", "EXIT_USAGE", "CLIError",
           "build_parser", "exit_status", "main", "parse_speeds"]


def _show_parameter_warnings() -> None:
    """Parameter warnings: each once per run (a fresh record per :func:`main`), one line on stderr.

    ``bike-pin: warning: ...``; other warnings keep Python's default display.
    """
    from ..params import ParameterWarning

    previous = warnings.showwarning
    if getattr(previous, "_bike_pin", False):  # main() called again in one process
        previous = previous._previous
    shown = set()

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ParameterWarning):
            text = str(message)
            if text not in shown:
                shown.add(text)
                print(f"bike-pin: warning: {text}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    show._bike_pin, show._previous = True, previous
    warnings.showwarning = show
    warnings.simplefilter("always", ParameterWarning)


def _resolve_params_arg(args) -> None:
    """``bicycleparameters:`` specs (with ``--bp-data``, ``--lean-rider``) become parameters once, here."""
    if getattr(args, "resolves_own_params", False):  # sweep, gait-maps: resolved with their own specs
        return
    spec = getattr(args, "params", None)
    bp_data, lean = getattr(args, "bp_data", None), getattr(args, "lean_rider", False)
    if spec is None and (bp_data or lean):
        raise CLIError("--bp-data / --lean-rider need --params bicycleparameters:NAME[+RIDER]")
    if spec is not None and (str(spec).startswith("bicycleparameters:") or bp_data or lean):
        from ..params import resolve_params

        args.params = resolve_params(spec, bp_data=bp_data, lean_rider=lean)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (see the module constants ``EXIT_*``)."""
    from ..util.signals import Interrupted, signals_as_interrupts

    with signals_as_interrupts() as guard:
        try:
            code = _main(argv)
        except KeyboardInterrupt as exc:
            name = exc.signame if isinstance(exc, Interrupted) else "SIGINT"
            print(f"bike-pin: interrupted by {name}", file=sys.stderr)
            code = EXIT_SIGINT
    if guard.received is not None:
        # a signal ended the command (the run was saved if it had started): 128 + signal number
        code = 128 + int(guard.received)
    return code


def _main(argv) -> int:
    # figures are files here: matplotlib (imported only by the commands that plot) without a display
    os.environ.setdefault("MPLBACKEND", "Agg")
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(commands=(command_of(argv),))  # the flags of the command that runs, no other's
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # -h (0) or a usage error (2, its one line already on stderr): a status as any other
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    _show_parameter_warnings()
    try:
        _resolve_params_arg(args)
        return args.func(args)
    except KeyboardInterrupt:
        raise
    except BrokenPipeError:
        # the reader went away (e.g. `| head`): stop quietly, as Unix tools do
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0
    except (ValueError, KeyError, OSError, ImportError, OverflowError, ArithmeticError) as exc:
        msg = str(exc.args[0]) if isinstance(exc, KeyError) and exc.args else str(exc)
        msg = " ".join(msg.split()) or type(exc).__name__  # one line
        print(f"bike-pin: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
