"""Bad input and faults on the command line: every bad input a clear error, every end of a run a status.

Each CLI case asserts: the documented exit status, ONE line on stderr naming the problem, no
traceback, and no file left behind in the working directory.  Most cases run the CLI in-process
(``bike_pin.cli.main``); a representative subset, the signals and the exit codes of a real run
use subprocesses.
"""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, cli, files_in

from bike_pin.cli import EXIT_EVENT, EXIT_FAILED, EXIT_SIGINT, EXIT_SIGTERM

# ---------------------------------------------------------------------------
# CLI, in-process: (argv, substring of the one-line message).  "{run}" is a valid saved run,
# "{dir}" the working directory, files named in `make` are created before the call.
BAD_CLI = [
    # linearize / stability: speeds are bounded (1e200 overflowed), numbers must be numbers
    (["linearize", "--speed", "1e200"], "--speed: must be >= -100 and <= 100"),
    (["linearize", "--speed", "-101"], "must be >= -100"),
    (["linearize", "--speed", "nan"], "must be finite"),
    (["linearize", "--speed", "fast"], "not a number"),
    (["linearize", "--params", "nope"], "unknown parameter preset 'nope'"),
    (["linearize", "--bogus"], "unrecognized arguments: --bogus"),
    (["stability", "--speeds", "0:1e9:1"], "--speeds must lie within [-100, 100]"),
    (["stability", "--speeds", "0:10:0"], "STEP > 0"),
    (["stability", "--speeds", "10:0:1"], "A <= B"),
    (["stability", "--speeds", "0:100:1e-5"], "at most 1000001"),
    (["stability", "--speeds", "5", "--plot", "eig.pdf"], "give a .png file name"),
    (["stability", "--speeds", "5", "--plot", "nodir/eig.png"], "does not exist"),
    (["stability", "--speeds", "5", "--controller", "nope"], "unknown controller 'nope'"),
    # simulate: scenario names, options that do not apply, ranges
    (["simulate", "warp"], "unknown scenario 'warp'; valid: free, propulsion"),
    (["simulate", "free", "--speed", "1e6"], "--speed must be >= -20 and <= 20"),
    (["simulate", "free", "--speed", "21"], "--speed must be"),
    (["simulate", "propulsion", "--speed", "3"], "--speed) does not apply to scenario 'propulsion'"),
    (["simulate", "propulsion", "--yaw-rate", "5"], "--yaw-rate) does not apply to scenario 'propulsion'"),
    (["simulate", "propulsion", "--steer-rate", "1"], "does not apply to scenario 'propulsion'"),
    (["simulate", "free", "--yaw-rate", "0.3"], "does not apply to scenario 'free'"),
    (["simulate", "free", "--feedforward"], "--feedforward) does not apply to scenario 'free'"),
    (["simulate", "free", "--track-time", "16"], "does not apply to scenario 'free'"),
    (["simulate", "lane-change", "--roll-law", "eq19"], "does not apply to scenario 'lane-change'"),
    (["simulate", "circle", "--y-d", "1"], "--y-d) does not apply to scenario 'circle'"),
    (["simulate", "circle", "--yaw-rate", "0"], "not 0"),
    (["simulate", "circle", "--yaw-rate", "5"], "--yaw-rate must be >= -2 and <= 2"),
    (["simulate", "circle", "--roll-law", "foo"], "invalid choice: 'foo'"),
    (["simulate", "free", "--rtol", "0"], "--rtol must be >= 1e-13"),
    (["simulate", "free", "--rtol", "-1"], "--rtol must be"),
    (["simulate", "free", "--rtol", "1"], "<= 0.01"),
    (["simulate", "free", "--atol", "0"], "--atol must be >= 1e-15"),
    (["simulate", "free", "--atol", "-1e-9"], "--atol must be"),
    (["simulate", "free", "--duration", "0"], "--duration must be > 0"),
    (["simulate", "free", "--duration", "-1"], "--duration must be > 0"),
    (["simulate", "free", "--duration", "1e9"], "<= 1000"),
    (["simulate", "free", "--duration", "inf"], "must be finite"),
    (["simulate", "free", "--duration"], "expected one argument"),
    (["simulate", "free", "--roll-rate", "100"], "--roll-rate must be"),
    (["simulate", "propulsion", "--amplitude", "5"], "--amplitude must be"),
    (["simulate", "propulsion", "--frequency", "0"], "--frequency must be > 0"),
    (["simulate", "propulsion", "--steer-kp", "0"], "--steer-kp must be > 0"),
    (["simulate", "propulsion", "--steer-kd", "-1"], "--steer-kd must be >= 0"),
    (["simulate", "propulsion", "--initial-steer", "3"], "--initial-steer must be"),
    (["simulate", "propulsion", "--switch-time", "0"], "--switch-time must be > 0"),
    (["simulate", "propulsion", "--switch-time", "30", "--duration", "20"], "must exceed --switch-time"),
    (["simulate", "lane-change", "--track-time", "5"], "need --switch-time < --track-time < --duration"),
    (["simulate", "lane-change", "--y-d", "1e6"], "--y-d must be"),
    (["simulate", "free", "--bogus", "1"], "unrecognized arguments"),
    # simulate: outputs checked before the run
    (["simulate", "free", "--out", "nodir/run.npz"], "--out nodir/run.npz: directory"),
    (["simulate", "free", "--out", "{dir}"], "is a directory"),
    (["simulate", "free", "--plot", "run.svg"], "give a .png file name"),
    (["simulate", "free", "--html", "nodir/run.html"], "does not exist"),
    (["simulate", "free", "--out", "a.npz", "--html", "a.npz"], "the same file is given for two outputs"),
    (["simulate", "free", "--out", "/nonexistent-top-level-dir/run.npz"], "does not exist"),
    # view: ranges, bounded output, options that do not apply
    (["view", "{run}", "--speed", "0"], "--speed: must be >= 0.001"),
    (["view", "{run}", "--speed", "-1"], "--speed: must be"),
    (["view", "{run}", "--speed", "1e-6"], "--speed: must be"),
    (["view", "{run}", "--html", "x.html", "--speed", "0.001", "--fps", "1000"], "key frames"),
    (["view", "{run}", "--fps", "1e9"], "--fps: must be >= 1 and <= 1000"),
    (["view", "{run}", "--fps", "0"], "--fps: must be"),
    (["view", "{run}", "--timeout", "-1"], "--timeout: must be > 0"),
    (["view", "{run}", "--timeout", "0"], "--timeout: must be > 0"),
    (["view", "{run}", "--wait", "--timeout", "5"], "--timeout and --wait exclude each other"),
    (["view", "{run}", "--html", "x.html", "--wait"], "--wait applies to the live viewer only"),
    (["view", "{run}", "--html", "x.html", "--timeout", "5"], "--timeout applies to the live viewer only"),
    (["view", "{run}", "--html", "nodir/x.html"], "--html nodir/x.html: directory"),
    (["view", "missing.npz", "--html", "x.html"], "no such run file: missing.npz"),
    (["view", "corrupt.npz", "--html", "x.html"], "is not a run saved by"),
    (["view", "badshape.npz", "--html", "x.html"], "q must have shape"),
    # urdf, reproduce, demo: outputs checked first
    (["urdf", "--out", "nodir/b.urdf"], "--out nodir/b.urdf: directory"),
    (["urdf", "--out", "{dir}"], "is a directory"),
    (["reproduce", "--readme", "missing.md", "--out", "docs_out"], "--readme missing.md: no such file"),
    (["reproduce", "--readme", "plain.md", "--out", "docs_out"], "has no validation block"),
    (["reproduce", "--out", "afile"], "not a directory"),
    (["demo", "--out", "afile", "--quiet"], "--out afile: exists and is not a directory"),
    (["demo", "--out", "afile/sub", "--quiet"], "afile is not a directory"),
    ([], "the following arguments are required"),
    # the study commands (sweep, gait-maps, compare-bicycles, optimize, optimize-docs): ranges through
    # the same helper, outputs checked before any work ("sw" is a sweep directory that is never created)
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "afile"], "--out afile: exists and is not a directory"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "afile/sw"], "afile is not a directory"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--workers", "-1"],
     "--workers: must be >= 0 and <= 256, got '-1'"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--workers", "1e9"], "--workers: must be an integer"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--workers", "300"], "--workers: must be"),
    (["sweep", "free", "--samples", "0", "--seed", "1", "--range", "speed=1:2", "--out", "sw"],
     "--samples: must be >= 1 and <= 1000000"),
    (["sweep", "free", "--samples", "2.5", "--seed", "1", "--range", "speed=1:2", "--out", "sw"],
     "--samples: must be an integer, got '2.5'"),
    (["sweep", "free", "--samples", "5", "--seed", "-1", "--range", "speed=1:2", "--out", "sw"],
     "--seed: must be >= 0 and <= 4294967295"),
    (["sweep", "free", "--samples", "5", "--range", "speed=1:2", "--out", "sw"], "need a seed"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--plot", "nodir/m.png"],
     "--plot nodir/m.png: directory"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--plot", "m.svg"], "give a .png file name"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--plot", "m.png"],
     "--plot: a gait map needs two swept settings"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--out", "sw", "--workers", "1", "--scheduler", "tcp://h:1"],
     "either --scheduler or --workers"),
    (["sweep", "free", "--out", "sw"], "give --grid"),
    (["sweep", "free", "--grid", "speed=1:2:1", "--speed", "3", "--out", "sw"], "speed both swept and fixed"),
    (["sweep", "free", "--grid", "sped=1:2:1", "--out", "sw"], "has no option 'sped'"),
    (["sweep", "free", "--grid", "speed=1:2:1"], "the following arguments are required: --out"),
    (["gait-maps", "--resolution", "1"], "--resolution: must be >= 2 and <= 200, got '1'"),
    (["gait-maps", "--resolution", "201"], "--resolution: must be"),
    (["gait-maps", "--resolution", "2.5"], "--resolution: must be an integer"),
    (["gait-maps", "--workers", "0"], "--workers: must be >= 1 and <= 256"),
    (["gait-maps", "--out", "afile"], "--out afile: exists and is not a directory"),
    (["gait-maps", "--out", "maps", "--cache", "afile/c"], "--cache afile/c: "),
    (["compare-bicycles", "--out", "afile"], "--out afile: exists and is not a directory"),
    (["compare-bicycles", "--out", "afile/sub"], "afile is not a directory"),
    (["optimize", "propulsion", "--nodes", "1"], "--nodes: must be >= 2 and <= 2000, got '1'"),
    (["optimize", "propulsion", "--nodes", "100000"], "--nodes: must be"),
    (["optimize", "propulsion", "--nodes", "2.5"], "--nodes: must be an integer"),
    (["optimize", "propulsion", "--max-iter", "0"], "--max-iter: must be >= 1 and <= 100000"),
    (["optimize", "propulsion", "--every", "0"], "--every: must be >= 1"),
    (["optimize", "propulsion", "--amplitude", "5"], "--amplitude: must be >= 0 and <= 1"),
    (["optimize", "propulsion", "--frequency", "0"], "--frequency: must be > 0"),
    (["optimize", "propulsion", "--duration", "nan"], "--duration: must be finite"),
    (["optimize", "propulsion", "--max-steer-torque", "-1"], "--max-steer-torque: must be >= 0.1 and <= 10000 N m"),
    (["optimize", "free"], "invalid choice: 'free'"),
    (["optimize", "propulsion", "--out", "afile"], "--out afile: exists and is not a directory"),
    (["optimize", "propulsion", "--plot", "g.pdf"], "give a .png file name"),
    (["optimize", "propulsion", "--plot", "nodir/g.png"], "--plot nodir/g.png: directory"),
    (["optimize", "propulsion", "--html", "nodir/g.html"], "--html nodir/g.html: directory"),
    (["optimize", "propulsion", "--plot", "g.png", "--html", "g.png"], "the same file is given for two outputs"),
    (["optimize-docs", "--nodes", "1"], "--nodes: must be >= 2 and <= 2000"),
    (["optimize-docs", "--nodes", "many"], "--nodes: must be an integer"),
    (["optimize-docs", "--out", "afile"], "--out afile: exists and is not a directory"),
]


def _make_inputs(d: Path, run_file: Path):
    (d / "corrupt.npz").write_text("not a zip")
    (d / "plain.md").write_text("# no markers\n")
    (d / "afile").write_text("x")
    with np.load(run_file) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["q"] = arrays["q"][:, :5]
    np.savez(d / "badshape.npz", **arrays)


@pytest.mark.parametrize("argv, match", BAD_CLI, ids=[" ".join(a)[:60] or "none" for a, _ in BAD_CLI])
def test_cli_bad_input(capsys, tmp_path, monkeypatch, run_file, argv, match):
    monkeypatch.chdir(tmp_path)
    _make_inputs(tmp_path, run_file)
    before = files_in(tmp_path)
    argv = [a.replace("{run}", str(run_file)).replace("{dir}", str(tmp_path)) for a in argv]
    code, out, err = cli(capsys, argv)
    assert_one_line_error(code, err, match)
    assert files_in(tmp_path) == before, "a failed command left a file behind"


# ---------------------------------------------------------------------------
# parameter files: the cases the params validation layer (realbikes branch) must reject
PARAM_FILE_CASES_NOW = [
    ("mass = 40.0", "mass = -40.0", "[rider] mass must be > 0"),
    ("radius = 0.3", "radius = nan", "radius"),
    ("[rider]", "[ridr]", "ridr"),
]


PARAM_FILE_CASES_PARAMS_LAYER = [
    ("radius = 0.3", "radius = true", "radius"),
    ("mass = 40.0", 'mass = "40"', "mass"),
    ("trail = 0.08", "trail = 100.0", "trail"),
    ("wheelbase = 1.02", "wheelbase = 1e6", "wheelbase"),
    ("mass = 2.0", "mass = 1e-300", "mass"),
    ("hinge = [0.3, 0.0, 0.7]", "hinge = [0.3, 5.0, 0.7]", "hinge"),
]


def _param_case(capsys, tmp_path, old, new, match):
    from bike_pin.params import dump_params_toml, get_preset

    text = dump_params_toml(get_preset("seed"))
    assert old in text
    f = tmp_path / "p.toml"
    f.write_text(text.replace(old, new, 1))
    code, out, err = cli(capsys, ["linearize", "--params", str(f)])
    return code, err


@pytest.mark.parametrize("old, new, match", PARAM_FILE_CASES_NOW + PARAM_FILE_CASES_PARAMS_LAYER)
def test_param_file_bad_input(capsys, tmp_path, old, new, match):
    """A parameter file no bicycle can have: exit 2, one line naming the field, no output."""
    code, err = _param_case(capsys, tmp_path, old, new, match)
    assert_one_line_error(code, err, match)


def test_cli_failed_run_exits_3_and_keeps_outputs(capsys, tmp_path, monkeypatch):
    import importlib

    sim = importlib.import_module("bike_pin.simulation")
    real = sim.RightHandSide.__call__

    def flaky(self, t, y):
        if t > 0.1:
            raise FloatingPointError("injected")
        return real(self, t, y)

    monkeypatch.setattr(sim.RightHandSide, "__call__", flaky)
    # the failure is injected into the Python loop's right-hand side: keep the run there
    monkeypatch.setattr("bike_pin.simulation.compiled_run.supports", lambda *a, **k: False)
    f = tmp_path / "run.npz"
    code, out, err = cli(capsys, ["simulate", "free", "--duration", "1", "--out", str(f), "--json", "--quiet"])
    d = json.loads(out)
    assert code == EXIT_FAILED and d["status"] == "failed" and "FloatingPointError: injected" in d["message"]
    assert sim.SimulationResult.load(f).status == "failed"


def test_cli_fell_exits_1(capsys):
    """A falling bicycle ends on its first terminal event, exit 1: a wheel unloads (lift_off) before the
    roll reaches the 1 rad fall angle (the normal forces come from the constrained dynamics)."""
    code, out, err = cli(capsys, ["simulate", "free", "--speed", "1", "--duration", "20", "--json", "--quiet"])
    s = json.loads(out)
    assert code == EXIT_EVENT and s["status"] == "lift_off" and abs(s["final"]["phi_r"]) > 0.5


def test_cli_one_failing_output_removes_the_others(capsys, tmp_path, monkeypatch):
    import bike_pin.replay as replay

    def broken(result, path, **kw):
        raise OSError(f"cannot write {path}: disk full (injected)")

    monkeypatch.setattr(replay, "export_html", broken)
    before = files_in(tmp_path)
    code, out, err = cli(capsys, ["simulate", "free", "--duration", "0.3", "--out", str(tmp_path / "r.npz"),
                                  "--plot", str(tmp_path / "r.png"), "--html", str(tmp_path / "r.html"),
                                  "--quiet"])
    assert_one_line_error(code, err, "disk full (injected)")
    assert files_in(tmp_path) == before


@pytest.mark.parametrize("existing", [False, True])
def test_demo_one_failing_output_removes_the_others(capsys, tmp_path, monkeypatch, existing):
    import bike_pin.replay as replay
    import bike_pin.scenarios as scenarios

    real_run = scenarios.run

    def short_run(name, params, **kw):  # the demo's run, cut short
        return real_run(name, params, switch_time=0.2, duration=0.4, **kw)

    def broken(result, path, **kw):
        raise OSError(f"cannot write {path}: disk full (injected)")

    monkeypatch.setattr(scenarios, "run", short_run)
    monkeypatch.setattr(replay, "export_html", broken)
    out = tmp_path / "demo" / "sub"
    if existing:
        out.mkdir(parents=True)
    before = files_in(tmp_path)
    code, _, err = cli(capsys, ["demo", "--out", str(out), "--quiet"])
    assert_one_line_error(code, err, "disk full (injected)")
    assert files_in(tmp_path) == before  # the run and the figure removed, and the directories made for them


def test_sweep_one_failing_figure_removes_the_others(capsys, tmp_path, monkeypatch):
    """Two parameter sets, two figures: the second fails, the first is removed, the table is kept."""
    import bike_pin.reports.maps as maps

    real = maps.plot_gait_map
    calls = []

    def second_fails(table, path, *a, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(f"cannot write {path}: disk full (injected)")
        return real(table, path, *a, **kw)

    monkeypatch.setattr(maps, "plot_gait_map", second_fails)
    code, _, err = cli(capsys, ["sweep", "free", "--params", "seed", "--params", "meijaard2007",
                                "--grid", "speed=4:5:1", "--grid", "roll_rate=0:0.1:0.1", "--duration", "0.1",
                                "--workers", "0", "--out", str(tmp_path / "sw"), "--plot", str(tmp_path / "m.png"),
                                "--quiet"])
    assert_one_line_error(code, err, "disk full (injected)")
    assert len(calls) == 2 and not any(Path(c).exists() for c in calls)
    assert [p.name for p in tmp_path.iterdir()] == ["sw"]  # the resumable table stays


# ---------------------------------------------------------------------------
# real subprocesses: a representative subset, exit codes and signals
SUBPROCESS_BAD = [
    (["linearize", "--speed", "1e200"], "--speed"),
    (["simulate", "propulsion", "--speed", "3", "--yaw-rate", "5"], "does not apply"),
    (["simulate", "free", "--rtol", "0"], "--rtol must be"),
    (["simulate", "free", "--duration", "2", "--out", "nodir/r.npz"], "does not exist"),
    (["reproduce", "--readme", "missing.md"], "no such file"),
]


def _bike_pin(args, cwd, **kw):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[1])] + (
        [os.environ["PYTHONPATH"]] if os.environ.get("PYTHONPATH") else [])))
    return subprocess.Popen([sys.executable, "-m", "bike_pin", *args], cwd=cwd, env=env, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, **kw)


def test_subprocess_bad_input(tmp_path):
    procs = [(_bike_pin(a, tmp_path), m) for a, m in SUBPROCESS_BAD]  # run side by side
    for p, match in procs:
        out, err = p.communicate(timeout=300)
        assert_one_line_error(p.returncode, err, match)
    assert files_in(tmp_path) == []


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, EXIT_SIGTERM), (signal.SIGINT, EXIT_SIGINT)])
def test_signal_saves_the_run_and_sets_the_exit_code(tmp_path, sig, code):
    from bike_pin.simulation import SimulationResult

    f = tmp_path / "run.npz"
    # the signal must arrive once the integration runs (start-up is slower on a loaded machine):
    # retry with a later signal if it came too early
    for delay in (4.0, 10.0, 25.0):
        # the numpy backend: a 1000 s run lasts ~30 s (the compiled one may finish before the signal)
        p = _bike_pin(["simulate", "free", "--duration", "1000", "--backend", "numpy", "--out", str(f),
                       "--json", "--quiet"], tmp_path)
        time.sleep(delay)
        p.send_signal(sig)
        out, err = p.communicate(timeout=120)
        if out.strip():
            break
    d = json.loads(out)
    assert p.returncode == code, err
    assert d["status"] == "interrupted" and signal.Signals(sig).name in d["message"]
    assert "Traceback" not in err
    r = SimulationResult.load(f)
    assert r.status == "interrupted" and 0 < r.t[-1] < 1000 and r.rhs_evaluations > 0
    assert r.segments and r.segments[-1][0] == "main" and r.segments[-1][2] == pytest.approx(r.t[-1], abs=0.011)
    assert files_in(tmp_path) == ["run.npz"]  # no temporary file left


@pytest.mark.parametrize("sig, code", [(signal.SIGTERM, EXIT_SIGTERM), (signal.SIGINT, EXIT_SIGINT)])
def test_a_signal_during_an_ipopt_solve_stops_the_command(tmp_path, sig, code):
    """CasADi catches what the progress callback raises and returns; the command must stop all the same.

    Before: IPOPT ended 'User_Requested_Stop' and the command went on (the replay, and in
    optimize-docs every later case) before exiting with the signal's status.
    """
    p = _bike_pin(["optimize", "propulsion", "--every", "1", "--workers", "0", "--json"], tmp_path)
    seen = []
    for line in p.stderr:  # the signal once IPOPT iterates
        seen.append(line)
        if "ipopt iteration" in line:
            break
    assert seen and "ipopt iteration" in seen[-1], "".join(seen)[-2000:]
    p.send_signal(sig)
    out, err = p.communicate(timeout=120)
    assert p.returncode == code, err
    assert f"interrupted by {signal.Signals(sig).name}" in err and "Traceback" not in err
    # nothing after the solve ran: no solver verdict, no replay, no summary
    assert "ipopt:" not in err and "replay" not in err and out.strip() == ""
