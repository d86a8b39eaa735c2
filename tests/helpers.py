"""Helpers the tests share: the CLI in-process, the one-line error check, a short run, both loops of a run."""
from pathlib import Path

from bike_pin.cli import EXIT_USAGE, main

README_MARKED = "# x\n<!-- validation:start -->\nold\n<!-- validation:end -->\n"


def files_in(d: Path):
    return sorted(str(p.relative_to(d)) for p in d.rglob("*"))


def cli(capsys, argv):
    """``main(argv)`` -> (exit status, stdout, stderr); argparse's errors are returned as statuses too."""
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, match, expected=EXIT_USAGE):
    assert code == expected, err
    assert err.count("\n") == 1 and err.endswith("\n"), repr(err)
    assert "Traceback" not in err and "error" in err
    assert match in err, err


def free_run(seed, **kw):
    """A run of ``seed`` from upright at 2 m/s (``simulate`` keywords)."""
    from bike_pin.kinematics import reference_configuration
    from bike_pin.simulation import simulate

    return simulate(seed, reference_configuration(seed), seed.upright_speeds(2.0), **kw)


def propulsion_schedule(model, **kw):
    """The segments of ``bike_pin.scenarios.propulsion`` (gait, then io-phi-rho, torque-limited as the options
    say) -> ``(q0, v0, segments, options)``; ``kw`` are :class:`PropulsionOptions` fields."""
    from bike_pin.control import make_io_law
    from bike_pin.scenarios.gait import balancing_gain, gait_segment, initial_state, limited
    from bike_pin.scenarios.options import PropulsionOptions
    from bike_pin.simulation import Segment

    opts = PropulsionOptions.from_mapping(kw)
    q0, v0 = initial_state(model, opts)
    K = balancing_gain(model)
    segs = [gait_segment(model, opts, K), Segment(opts.duration, make_io_law(model, "io-phi-rho"), "io-phi-rho")]
    return q0, v0, limited(model, segs, opts), opts


def both_loops(model, q0, v0, **kw):
    """The same run on the compiled closed loop and on the Python loop (the reference): ``(compiled, python)``."""
    from bike_pin.simulation import simulate

    return simulate(model, q0, v0, loop="compiled", **kw), simulate(model, q0, v0, loop="python", **kw)
