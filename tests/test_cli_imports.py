"""What a ``bike-pin`` process imports (issue 23, fast start): each command pulls in only what it needs.

Each case runs the command line in a fresh interpreter, as ``python -m bike_pin ARGS`` does, and
reads that process's ``sys.modules`` at exit: the parser and ``bike-pin --help`` need neither
NumPy, Pinocchio nor SciPy, nor does a command's ``--help``; ``urdf`` and ``linearize`` (numpy
backend) need no Dask, CasADi, plotting, viewer, table or symbolic package (``urdf`` writes text:
no Pinocchio either; the compiled backend's exact linearization differentiates with CasADi); a run on
the compiled backend (``simulate propulsion``), its design read back from the design cache, needs
no SciPy, SymPy, CasADi or plotting.  The start-up times these imports cost are measured in ``benchmarks/run.py`` (rows
``cli --help``, ``cli propulsion 20 s``), never here.
"""
import json
import os
import subprocess
import sys

import pytest

#: Packages no start-up of the command line imports unless its command needs them.
HEAVY = ("dask", "distributed", "casadi", "matplotlib", "meshcat", "pandas", "pyarrow", "sympy")

#: Runs ``bike_pin`` as ``python -m bike_pin`` does (its exit status kept), then writes the top-level
#: names of the modules the process imported to the file $PROBE_OUT.
PROBE = """
import json, os, runpy, sys
sys.argv = ["bike-pin"] + json.loads(os.environ["PROBE_ARGV"])
code = 0
try:
    runpy.run_module("bike_pin", run_name="__main__", alter_sys=True)
except SystemExit as exc:
    code = exc.code
with open(os.environ["PROBE_OUT"], "w") as f:
    json.dump({"code": code, "modules": sorted({m.split(".")[0] for m in sys.modules})}, f)
"""


def imported(tmp_path, *argv):
    """``(exit status, top-level modules imported, stdout, stderr)`` of ``bike-pin ARGV`` in a fresh process."""
    out = tmp_path / "modules.json"
    env = {**os.environ, "PROBE_ARGV": json.dumps(list(argv)), "PROBE_OUT": str(out)}
    r = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, env=env, timeout=600)
    assert out.exists(), r.stderr
    d = json.loads(out.read_text())
    return d["code"], set(d["modules"]), r.stdout, r.stderr


def test_linearize_on_numpy_imports_its_model_and_nothing_heavy(tmp_path):
    # also the probe's own check: a command that needs NumPy and Pinocchio is seen to import them
    code, mods, out, err = imported(tmp_path, "linearize", "--backend", "numpy", "--json")
    assert code == 0, err
    assert json.loads(out)["params"] == "seed"
    assert {"numpy", "pinocchio"} <= mods
    # the exact linearization of the compiled backend differentiates with CasADi; the numpy one needs none
    assert sorted(mods & set(HEAVY)) == []


def test_help_imports_neither_numpy_nor_pinocchio_nor_scipy(tmp_path):
    code, mods, out, err = imported(tmp_path, "--help")
    assert code == 0, err
    assert "simulate" in out and "optimize" in out
    assert sorted(mods & {"numpy", "pinocchio", "scipy", *HEAVY}) == []


@pytest.mark.parametrize("argv", [["linearize", "--help"], ["optimize", "cruise", "--help"], ["view", "--help"]])
def test_a_command_help_imports_nothing_heavy(tmp_path, argv):
    code, mods, out, err = imported(tmp_path, *argv)
    assert code == 0, err
    assert "usage: bike-pin" in out
    assert sorted(mods & {"numpy", "pinocchio", "scipy", *HEAVY}) == []


def test_urdf_imports_no_pinocchio_and_nothing_heavy(tmp_path):
    code, mods, out, err = imported(tmp_path, "urdf")
    assert code == 0, err
    assert out.startswith("<?xml") and "<robot" in out
    assert sorted(mods & {"pinocchio", "scipy", *HEAVY}) == []


@pytest.mark.skipif(os.environ.get("BIKE_PIN_BACKEND") == "numpy", reason="the compiled path (numpy's uses LAPACK)")
def test_a_compiled_propulsion_run_imports_no_scipy_sympy_casadi_or_plotting(tmp_path):
    argv = ("simulate", "propulsion", "--json")
    imported(tmp_path, *argv)  # the first fills the design cache (when it is cold)
    code, mods, out, err = imported(tmp_path, *argv)
    assert code == 0, err
    assert json.loads(out)["status"] == "finished"
    # the run went through the compiled loop (bike_pin.compiled.loop's extension, "_bp_loop_<key>")
    assert any(m.startswith("_bp_loop_") for m in mods), sorted(m for m in mods if m.startswith("_bp"))
    assert sorted(mods & {"scipy", *HEAVY}) == []


@pytest.mark.parametrize("argv", [
    ["simulate", "propulsion", "--duration", "5", "--json"],
    ["linearize", "--speed", "4.6"],
    ["urdf", "--params", "meijaard2007"],
    ["optimize", "cruise", "--speed", "3"],
    ["sweep", "free", "--grid", "speed=4:5:1", "--out", "x"],
])
def test_the_parser_of_the_command_that_runs_parses_as_the_whole_one(argv):
    from bike_pin.cli.parser import build_parser, command_of

    def parsed(parser):
        d = vars(parser.parse_args(argv))
        return {k: (getattr(v, "__name__", v) if callable(v) else v) for k, v in d.items()}

    assert command_of(argv) == argv[0]
    one, whole = build_parser(commands=(argv[0],)), build_parser()
    assert parsed(one) == parsed(whole)
    # the help of the command, and of bike-pin itself, are the whole parser's
    sub = {p: next(a for a in p._actions if a.dest == "command").choices for p in (one, whole)}
    assert sub[one][argv[0]].format_help() == sub[whole][argv[0]].format_help()
    assert build_parser(commands=()).format_help() == whole.format_help()


def test_a_word_that_is_no_command_names_none():
    from bike_pin.cli.parser import COMMAND_NAMES, command_of

    assert command_of(["-h"]) is None and command_of([]) is None and command_of(["simulat", "x"]) is None
    assert "simulate" in COMMAND_NAMES and "optimize-docs" in COMMAND_NAMES


def test_the_toolchain_reads_casadis_version_as_importlib_metadata_does_without_either_import():
    probe = ("import json, sys; from bike_pin.compiled import build; where, version = build.casadi_location(); "
             "before = sorted({'casadi', 'importlib.metadata'} & set(sys.modules)); import importlib.metadata; "
             "print(json.dumps([str(where), version, importlib.metadata.version('casadi'), before]))")
    r = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    where, version, expected, before = json.loads(r.stdout)
    assert version == expected and before == []
    assert os.path.isfile(os.path.join(where, "__init__.py"))
