"""Hardening, second round, item 8: the commands the physics issues added meet the same contract.

``simulate cruise``, ``optimize cruise``, ``steady-docs``, design sweeps by parameter name and the
resistance options: bad input is exit 2, ONE line on stderr naming the option and what it must be,
and nothing left behind (the CLI in-process, from an empty working directory).
"""
import pytest
from helpers import assert_one_line_error, cli, files_in

SWEEP = ["--out", "s", "--workers", "0"]
BAD_NEW = [
    # simulate cruise: the start speed, the steady test, the gait, the power limit, the output
    (["simulate", "cruise", "--speed", "-1"], "--speed must be > 0 m/s for cruise"),
    (["simulate", "cruise", "--speed", "0"], "--speed must be > 0 m/s for cruise"),
    (["simulate", "cruise", "--speed", "1e-320"], "not a denormal"),
    (["simulate", "cruise", "--speed", "1e6"], "--speed must be >= -20 and <= 20"),
    (["simulate", "cruise", "--steady-tol", "0"], "--steady-tol must be > 0 and <= 0.5"),
    (["simulate", "cruise", "--steady-tol", "-1"], "--steady-tol must be > 0 and <= 0.5"),
    (["simulate", "cruise", "--steady-cycles", "0"], "--steady-cycles must be >= 2"),
    (["simulate", "cruise", "--steady-cycles", "2.5"], "--steady-cycles (option steady_cycles) must be an integer"),
    (["simulate", "cruise", "--duration", "0"], "--duration must be > 0"),
    (["simulate", "cruise", "--duration", "0.1"], "the steady test needs more than --steady-cycles"),
    (["simulate", "cruise", "--frequency", "0"], "--frequency must be > 0"),
    (["simulate", "cruise", "--amplitude", "-0.3"], "--amplitude must be >= 0"),
    (["simulate", "cruise", "--max-mean-power", "0"], "--max-mean-power must be > 0"),
    (["simulate", "cruise", "--max-mean-power", "1e-320"], "--max-mean-power must be > 0"),
    (["simulate", "cruise", "--human-limits", "maybe"], "invalid choice: 'maybe'"),
    (["simulate", "cruise", "--out", ""], "--out: empty file name"),
    (["simulate", "cruise", "--resistance", "mud"], "unknown resistance set 'mud'"),
    (["simulate", "cruise", "--resistance", ""], "--resistance (option resistance) must be a non-empty text"),
    # the resistance options of every scenario
    (["simulate", "propulsion", "--friction", "nan"], "--friction: must be finite"),
    (["simulate", "propulsion", "--rolling-coefficient", "inf"], "--rolling-coefficient: must be finite"),
    (["simulate", "propulsion", "--rolling-coefficient", "2"], "--rolling-coefficient must be >= 0 and <= 0.1"),
    (["simulate", "propulsion", "--drag-area", "1e9"], "--drag-area must be >= 0 and <= 5"),
    (["simulate", "propulsion", "--friction", "1e9"], "--friction must be > 0 and <= 5"),
    # optimize cruise: one problem, bounded sizes, positive targets
    (["optimize", "cruise", "--speed", "0"], "--speed: must be > 0 and <= 12 m/s"),
    (["optimize", "cruise", "--speed", "-1"], "--speed: must be > 0 and <= 12 m/s"),
    (["optimize", "cruise", "--speed", "1e-320"], "not a denormal"),
    (["optimize", "cruise", "--max-power", "0"], "--max-power: must be > 0 and <= 2000 W"),
    (["optimize", "cruise", "--max-power", "-5"], "--max-power: must be > 0 and <= 2000 W"),
    (["optimize", "cruise", "--speed", "1", "--max-power", "10"], "needs exactly one of --speed V"),
    (["optimize", "cruise"], "needs exactly one of --speed V"),
    (["optimize", "cruise", "--speed", "1", "--nodes", "1"], "--nodes: must be >= 4 and <= 400"),
    (["optimize", "cruise", "--speed", "1", "--nodes", "100000"], "--nodes: must be >= 4 and <= 400"),
    (["optimize", "cruise", "--speed", "1", "--out", ""], "--out: empty directory name"),
    (["optimize", "cruise", "--speed", "1", "--friction", "0"], "--friction: must be > 0 and <= 5"),
    # steady-docs: the study's sizes, its directories and its cluster
    (["steady-docs", "--out", ""], "--out: empty directory name"),
    (["steady-docs", "--cache", ""], "--cache: must be a non-empty text"),
    (["steady-docs", "--resolution", "0"], "--resolution: must be >= 2 and <= 200"),
    (["steady-docs", "--resolution", "1000"], "--resolution: must be >= 2 and <= 200"),
    (["steady-docs", "--scheduler", ""], "--scheduler: must be a non-empty text"),
    (["steady-docs", "--workers", "-1"], "--workers: must be >= 1 and <= 256"),
    # design sweeps by parameter name: the parameter's own range, names that are no parameter, every point
    (["sweep", "cruise", "--grid", "head_angle=100", *SWEEP], "design parameter head_angle must be > 0 and < 1.5708"),
    (["sweep", "cruise", "--grid", "rider.mass=-5", *SWEEP], "design parameter rider.mass must be >= 0.001"),
    (["sweep", "cruise", "--grid", "rear_wheel.radius=0", *SWEEP], "design parameter rear_wheel.radius must be > 0"),
    (["sweep", "cruise", "--grid", "rear_wheel.mass=1e-320", *SWEEP], "not a denormal"),
    (["sweep", "cruise", "--grid", "rider.nosuch=1", *SWEEP], "scenario 'cruise' has no option 'rider.nosuch'"),
    (["sweep", "cruise", "--grid", "__class__=1", *SWEEP], "scenario 'cruise' has no option '__class__'"),
    (["sweep", "cruise", "--grid", "trail=nan", *SWEEP], "option 'trail' must be finite"),
    (["sweep", "cruise", "--grid", "trail=inf", *SWEEP], "option 'trail' must be finite"),
    (["sweep", "cruise", "--grid", "speed=0,1", *SWEEP], "point {'speed': 0.0}: --speed must be > 0 m/s"),
    (["sweep", "cruise", "--grid", "steady_tol=0,1e-3", *SWEEP], "--steady-tol must be > 0 and <= 0.5"),
]


@pytest.mark.parametrize(("argv", "match"), BAD_NEW, ids=[" ".join(a)[:70] for a, _ in BAD_NEW])
def test_new_commands_bad_input(capsys, tmp_path, monkeypatch, argv, match):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, argv)
    assert_one_line_error(code, err, match)
    assert files_in(tmp_path) == [], "a failed command left a file behind"


def test_steady_docs_refuses_workers_with_a_scheduler(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = cli(capsys, ["steady-docs", "--workers", "2", "--scheduler", "tcp://127.0.0.1:1",
                                "--cache", "c", "--out", "o"])
    assert_one_line_error(code, err, "either --workers or --scheduler, not both")
    assert files_in(tmp_path) == []
