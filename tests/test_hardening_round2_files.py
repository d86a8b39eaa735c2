"""Hardening, second round (issue 22), files: run files, sweep stores, the compiled cache, schedulers, data dirs.

Each bad-input case asserts the exit status (or the exception type and its message), ONE line on
stderr, and that nothing was left behind; the fault cases (foreign files in a store, a corrupt cache
entry) assert that nothing was lost.  The CLI runs in-process (``bike_pin.cli.main``); a few cases
go through a subprocess (``slow``).
"""
import contextlib
import json
import os
import socket
import subprocess
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_one_line_error, cli, files_in

import bike_pin as bp
from bike_pin.studies import SweepError

ROOT = Path(__file__).resolve().parents[1]
BP_DATA = ROOT / "tests" / "data" / "bicycleparameters"


# ---------------------------------------------------------------------------
# 5. files: an npz whose info or metadata has another type is a one-line error of `view`
def _rewrite_info(src: Path, dst: Path, change) -> None:
    with np.load(src, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    info = json.loads(str(arrays["info"]))
    change(info)
    arrays["info"] = np.array(json.dumps(info))
    np.savez_compressed(dst, **arrays)


BAD_INFO = [
    ("meta list", lambda i: i.update(meta=[1, 2]), "meta is a list"),
    ("meta text", lambda i: i.update(meta="seed"), "meta is a str"),
    ("meta null", lambda i: i.update(meta=None), "meta is a NoneType"),
    ("params number", lambda i: i["meta"].update(params=3), "meta['params'] is a int"),
    ("params_set list", lambda i: i["meta"].update(params_set=[1]), "meta['params_set'] is a list"),
    ("scenario list", lambda i: i["meta"].update(scenario=["free"]), "meta['scenario'] is a list"),
    ("status number", lambda i: i.update(status=0), "its status must be a string"),
    ("message list", lambda i: i.update(message=["x"]), "message is a list"),
    ("success text", lambda i: i.update(success="yes"), "success is a str"),
    ("t_event text", lambda i: i.update(t_event="1"), "t_event is a str"),
    ("segments text", lambda i: i.update(segments="abc"), "status must be a string and its segments a list"),
    ("segments pairs", lambda i: i.update(segments=[[0, 1]]), "segments must be (name, t_start, t_end)"),
    ("wall text", lambda i: i.update(wall_time_s="fast"), "wall_time_s is a str"),
    ("evaluations float", lambda i: i.update(rhs_evaluations=1.5), "rhs_evaluations is a float"),
]


@pytest.mark.parametrize(("what", "change", "match"), BAD_INFO, ids=[c[0] for c in BAD_INFO])
def test_view_rejects_info_of_another_type(capsys, tmp_path, monkeypatch, run_file, what, change, match):
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "bad.npz"
    _rewrite_info(run_file, bad, change)
    code, _, err = cli(capsys, ["view", str(bad), "--html", "out.html"])
    assert_one_line_error(code, err, match)
    assert files_in(tmp_path) == ["bad.npz"]


# ---------------------------------------------------------------------------
# 5. the sweep store: foreign files are reported and left alone, a key of another type is an error
def _row(key: str, **kw) -> dict:
    return {"key": key, "scenario": "free", "status": "finished", "final_speed": 4.5, **kw}


def _foreign(path: Path, **cols) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table(cols or {"key": ["theirs"], "value": [1.0]}), path)
    return path.read_bytes()


@pytest.mark.parametrize("name", ["data.parquet", "pt-notahash.parquet", "part-x.parquet", "PT-0123456789.parquet",
                                  "export-2024.parquet"])
def test_store_leaves_foreign_files_alone(tmp_path, capsys, name):
    from bike_pin.studies import SweepStore

    store = SweepStore(tmp_path)
    payload = _foreign(store.dir / name)
    for k in ("0123456789abcdef0123", "fedcba9876543210fedc"):
        store.add(_row(k))
    store.compact()
    table = store.load()
    assert sorted(table["key"]) == ["0123456789abcdef0123", "fedcba9876543210fedc"]  # never merged
    assert (store.dir / name).read_bytes() == payload  # never deleted nor changed
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not written by a sweep left alone" in err and name in err


@pytest.mark.parametrize(("cols", "match"), [
    ({"key": [1, 2]}, "column 'key' is of type int64, expected string"),
    ({"key": [1.5]}, "column 'key' is of type double"),
    ({"key": [b"x"]}, "column 'key' is of type binary"),
    ({"name": ["x"]}, "no column 'key'"),
])
def test_store_file_of_another_program_is_named(tmp_path, cols, match):
    from bike_pin.studies import SweepError, SweepStore

    store = SweepStore(tmp_path)
    store.add(_row("0123456789abcdef0123"))
    bad = store.dir / "pt-aaaaaaaaaaaaaaaaaaaa.parquet"
    payload = _foreign(bad, **cols)
    with pytest.raises(SweepError, match=match) as info:
        store.load()
    assert str(bad) in str(info.value)
    assert bad.read_bytes() == payload and (store.dir / "pt-0123456789abcdef0123.parquet").exists()


def test_store_file_that_is_not_parquet_is_named(tmp_path):
    from bike_pin.studies import SweepError, SweepStore

    store = SweepStore(tmp_path)
    bad = store.dir / "pt-bbbbbbbbbbbbbbbbbbbb.parquet"
    bad.write_bytes(b"PAR1 not really")
    with pytest.raises(SweepError, match="not a readable Parquet file of a sweep"):
        store.load()
    assert bad.read_bytes() == b"PAR1 not really"


def test_cli_sweep_with_a_key_of_another_type_is_one_line(capsys, tmp_path):
    from bike_pin.studies import SweepStore

    store = SweepStore(tmp_path / "s")
    _foreign(store.dir / "pt-cccccccccccccccccccc.parquet", key=[7])
    code, _, err = cli(capsys, ["sweep", "free", "--grid", "speed=4:5:1", "--duration", "0.1", "--out",
                                str(tmp_path / "s"), "--workers", "0", "--quiet"])
    assert_one_line_error(code, err, "column 'key' is of type int64")
    assert files_in(tmp_path / "s") == ["points", "points/pt-cccccccccccccccccccc.parquet"]


# ---------------------------------------------------------------------------
# summary counts in the status vocabulary
@pytest.mark.parametrize(("statuses", "expected"), [
    ([], (0, {}, 0)),
    (["finished"] * 3, (0, {}, 0)),
    (["finished", "fell", "fell", "failed"], (3, {"failed": 1, "fell": 2}, 1)),
    (["torque_limit", "lost", "error"], (3, {"error": 1, "lost": 1, "torque_limit": 1}, 0)),
    (["failed", "failed"], (2, {"failed": 2}, 2)),
])
def test_summary_counts_use_the_status_vocabulary(statuses, expected):
    from bike_pin.studies.sweeps.engine import status_counts

    c = status_counts(statuses)
    assert (c["not_finished"], c["not_finished_by_status"], c["failed"]) == expected


def test_sweep_summary_breaks_down_what_did_not_finish(capsys, tmp_path):
    code, out, err = cli(capsys, ["sweep", "propulsion", "--grid", "amplitude=0.3:0.4:0.1", "--duration", "3",
                                  "--switch-time", "1", "--out", str(tmp_path / "s"), "--workers", "0", "--json",
                                  "--quiet"])
    s = json.loads(out)
    assert code == 0 and s["points"] == 2
    statuses = [r["status"] for r in s["table"]]
    assert s["not_finished"] == sum(x != "finished" for x in statuses)
    assert s["failed"] == statuses.count("failed")
    assert sum(s["not_finished_by_status"].values()) == s["not_finished"]


# ---------------------------------------------------------------------------
# 5. the compiled cache: a corrupt entry is named and rebuilt, before anything is loaded
class _Builder:
    """A build of two files, one of them loaded (``.so``), counting its calls."""

    def __init__(self):
        self.calls = 0

    def __call__(self, tmp: Path) -> dict:
        self.calls += 1
        (tmp / "mod.so").write_bytes(b"\x7fELF" + bytes(range(256)) * 64)
        (tmp / "f.casadi").write_text("casadi function " * 100)
        (tmp / "notes.txt").write_text("kept")
        return {"kind": "test"}


CORRUPTIONS = [
    ("truncated so", lambda d: (d / "mod.so").write_bytes((d / "mod.so").read_bytes()[:100]), "mod.so"),
    ("empty so", lambda d: (d / "mod.so").write_bytes(b""), "mod.so"),
    ("same size so", lambda d: (d / "mod.so").write_bytes(b"\0" * (d / "mod.so").stat().st_size),
     "another SHA-256"),
    ("truncated casadi", lambda d: (d / "f.casadi").write_text("casadi"), "f.casadi"),
    ("missing casadi", lambda d: (d / "f.casadi").unlink(), "missing"),
    ("grown txt", lambda d: (d / "notes.txt").write_text("kept and more"), "notes.txt"),
    ("truncated json", lambda d: (d / "build.json").write_text((d / "build.json").read_text()[:20]),
     "build.json is corrupt (JSONDecodeError)"),
    ("json list", lambda d: (d / "build.json").write_text("[1]"), "build.json is corrupt (ValueError)"),
    ("json binary", lambda d: (d / "build.json").write_bytes(b"\xff\xfe\x00"), "build.json is corrupt"),
]


@pytest.mark.parametrize(("what", "corrupt", "named"), CORRUPTIONS, ids=[c[0] for c in CORRUPTIONS])
def test_corrupt_cache_entry_is_named_and_rebuilt(tmp_path, capsys, what, corrupt, named):
    from bike_pin.compiled.build import build_once

    final, build = tmp_path / "model-x", _Builder()
    first = build_once(final, build)
    assert build.calls == 1 and set(first["files"]) == {"mod.so", "f.casadi", "notes.txt"}
    assert first["files"]["mod.so"][1] is not None and first["files"]["notes.txt"][1] is None
    assert build_once(final, build) == first and build.calls == 1  # a whole entry is reused
    capsys.readouterr()
    corrupt(final)
    again = build_once(final, build)
    err = capsys.readouterr().err
    assert build.calls == 2 and err.count("\n") == 1 and named in err and "rebuilding it" in err
    assert again["files"] == first["files"] and (final / "mod.so").read_bytes() == b"\x7fELF" + bytes(range(256)) * 64
    assert build_once(final, build) == again and build.calls == 2
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_cache_entry_of_before_the_manifest_is_kept(tmp_path):
    from bike_pin.compiled.build import build_once

    final = tmp_path / "generator-x"
    final.mkdir()
    (final / "build.json").write_text(json.dumps({"kind": "generator"}))
    build = _Builder()
    assert build_once(final, build) == {"kind": "generator"} and build.calls == 0


# ---------------------------------------------------------------------------
# 5. schedulers: a connect timeout, nothing left behind
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_refused_scheduler_fails_within_the_timeout_and_leaves_nothing(tmp_path):
    from bike_pin.studies import SweepError
    from bike_pin.studies.sweeps.engine import CONNECT_TIMEOUT

    assert CONNECT_TIMEOUT <= 10
    t0 = time.monotonic()
    with pytest.raises(SweepError, match="cannot reach it within 10 s"):
        bp.sweep("free", grid={"speed": [4.0]}, out=tmp_path / "s", scheduler=f"tcp://127.0.0.1:{_free_port()}")
    assert time.monotonic() - t0 < CONNECT_TIMEOUT + 5
    assert not (tmp_path / "s").exists()


@pytest.mark.slow
def test_silent_scheduler_fails_within_the_timeout_and_leaves_nothing(capsys, tmp_path):
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(8)  # accepts connections (the kernel's backlog) and never answers
    try:
        t0 = time.monotonic()
        code, _, err = cli(capsys, ["sweep", "free", "--grid", "speed=4:5:1", "--out", str(tmp_path / "s"),
                                    "--scheduler", f"tcp://127.0.0.1:{srv.getsockname()[1]}", "--quiet"])
        assert time.monotonic() - t0 < 15
    finally:
        srv.close()
    assert_one_line_error(code, err, "cannot reach it within 10 s")
    assert files_in(tmp_path) == []


# ---------------------------------------------------------------------------
# 4. data directories: raw measurements checked (errors name the file and the field), never written to
def _bp_copy(tmp_path: Path, old: str | None = None, new: str | None = None, text: str | None = None) -> Path:
    import shutil

    d = tmp_path / "bp"
    shutil.copytree(BP_DATA, d)
    f = d / "bicycles" / "Browser" / "RawData" / "BrowserMeasured.txt"
    if text is not None:
        f.write_text(text)
    elif old is not None:
        body = f.read_text()
        assert old in body
        f.write_text(body.replace(old, new, 1))
    return d


RAW_BAD = [
    ("mF = 2.02+/-0.02", "mF = -2.02+/-0.02", "mF = -2.02 must be > 0 (a mass [kg])"),
    ("mR = 3.11+/-0.02", "mR = 0+/-0.02", "mR = 0 must be > 0 (a mass [kg])"),
    ("lF = 0.293+/-0.001", "lF = -0.293+/-0.001", "lF = -0.293 must be > 0 (a length or distance [m])"),
    ("w = 1.121+/-0.002", "w = 0.0+/-0.002", "w = 0 must be > 0 (a length or distance [m])"),
    ("dR = 27.85+/-0.01", "dR = -27.85+/-0.01", "dR = -27.85 must be > 0"),
    ("nR = 13", "nR = 0", "nR = 0 must be > 0 (a number of wheel revolutions)"),
    ("g = 9.81 +/- 0.01", "g = -9.81 +/- 0.01", "g = -9.81 must be > 0"),
    ("mB = 9.86+/-0.02", "mB = 9.86+/--0.02", "sigma >= 0"),
    ("mB = 9.86+/-0.02", "mB = heavy", "'heavy' is not a number"),
    ("mB = 9.86+/-0.02", "mB = nan", "must be finite"),
    ("mB = 9.86+/-0.02", "mB 9.86", "expected NAME = VALUE"),
]


@pytest.mark.parametrize(("old", "new", "match"), RAW_BAD, ids=[n for _, n, _ in RAW_BAD])
def test_raw_measurements_are_checked(capsys, tmp_path, old, new, match):
    d = _bp_copy(tmp_path, old, new)
    before = files_in(d)
    code, _, err = cli(capsys, ["linearize", "--params", "bicycleparameters:Browser", "--bp-data", str(d)])
    assert_one_line_error(code, err, match)
    assert "BrowserMeasured.txt" in err  # names the file
    assert files_in(d) == before


@pytest.mark.parametrize("text", ["", "# only a comment\n", "\n\n"])
def test_an_empty_measurement_file_is_an_error_and_nothing_is_written(capsys, tmp_path, text):
    d = _bp_copy(tmp_path, text=text)
    before = files_in(d)
    code, _, err = cli(capsys, ["linearize", "--params", "bicycleparameters:Browser", "--bp-data", str(d)])
    assert_one_line_error(code, err, "no measurements (an empty measurement file)")
    assert files_in(d) == before


def test_an_import_never_writes_into_the_data_directory(tmp_path):
    from bike_pin.params.bicycleparameters import import_bicycle

    d = _bp_copy(tmp_path)
    before = {p: p.stat().st_mtime_ns for p in d.rglob("*")}
    with _quiet():
        imported = import_bicycle("Browser", "Jason", d)
    assert imported.params.name == "Browser+Jason" and imported.params.total_mass > 80
    assert {p: p.stat().st_mtime_ns for p in d.rglob("*")} == before


@contextlib.contextmanager
def _quiet():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        yield


@pytest.mark.parametrize(("name", "body", "warns"), [("Yellow", "H", False), ("Yellowrev", "H", False),
                                                     ("Browser", "B", True)])
def test_triangle_warnings_respect_the_measured_sigmas(name, body, warns):
    from bike_pin.params import InertiaWarning
    from bike_pin.params.bicycleparameters import benchmark_parameters, import_bicycle
    from bike_pin.params.bicycleparameters.convert import TRIANGLE_SIGMAS, triangle_violation

    v, s = triangle_violation(benchmark_parameters(name), body)
    assert v > 0 and s > 0 and (v > TRIANGLE_SIGMAS * s) == warns  # a violation, measured with its sigma
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        import_bicycle(name)
    inertia = [str(w.message) for w in seen if issubclass(w.category, InertiaWarning)]
    assert bool(inertia) == warns, inertia
    assert all(f"({body})" in m for m in inertia)


@pytest.mark.parametrize("argv", [["gait-maps", "--resolution", "2"], ["steady-docs", "--small"]],
                         ids=["gait-maps", "steady-docs"])
def test_a_refused_scheduler_leaves_no_page_directory(capsys, tmp_path, argv):
    """The scheduler is probed before OUT is created: a refused one leaves neither OUT nor the cache."""
    code, _, err = cli(capsys, [*argv, "--out", str(tmp_path / "o"), "--cache", str(tmp_path / "c"), "--quiet",
                                "--scheduler", f"tcp://127.0.0.1:{_free_port()}"])
    assert_one_line_error(code, err, "cannot reach it within 10 s")
    assert files_in(tmp_path) == []


# ---------------------------------------------------------------------------
# 5. stores: a read-only OUT/points is found before any point runs
@contextlib.contextmanager
def _read_only(d: Path):
    """``d`` made unwritable: by its mode bits, or (as root, whom they do not stop) immutable (chattr +i)."""
    if os.geteuid() != 0:
        d.chmod(0o555)
        try:
            yield
        finally:
            d.chmod(0o755)
        return
    if subprocess.run(["chattr", "+i", str(d)], capture_output=True).returncode != 0:
        pytest.skip("running as root without chattr +i: no directory here is read-only")
    try:
        yield
    finally:
        subprocess.run(["chattr", "-i", str(d)], check=True)


def test_a_read_only_points_directory_is_an_error_before_any_point(capsys, tmp_path):
    out = tmp_path / "s"
    (out / "points").mkdir(parents=True)
    argv = ["sweep", "free", "--grid", "speed=4:5:1", "--out", str(out), "--workers", "0", "--quiet"]
    with _read_only(out / "points"):
        code, _, err = cli(capsys, argv)
        assert_one_line_error(code, err, "cannot write the sweep's results there")
        assert str(out / "points") in err
        # the API: the same error before the first point runs (which used to fail storing its row)
        with pytest.raises(SweepError, match="cannot write the sweep's results there"):
            bp.sweep("free", grid={"speed": [4.0, 5.0]}, out=out, workers=0)
    assert files_in(out) == ["points"]


# ---------------------------------------------------------------------------
# 5. stores: a killed Dask worker is one line; the sweep goes on and keeps every finished point
def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def test_a_point_process_whose_worker_is_gone_ends_without_a_traceback():
    """The worker's end of the pipe closed (a killed worker): the point process's answer finds no reader."""
    import pickle
    import sys

    from bike_pin.studies.sweeps import POINT_PROCESS_MODULE

    proc = subprocess.Popen([sys.executable, "-m", POINT_PROCESS_MODULE], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=_env(), cwd=ROOT)
    proc.stdout.close()  # nobody will read its answer
    pickle.dump(("warm", []), proc.stdin)
    proc.stdin.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=60) != 0  # it ends (it has no one to answer), quietly
    assert err == "", err


@pytest.mark.slow
@pytest.mark.parametrize("when", ["setup", "point"])
def test_a_killed_dask_worker_is_one_line_and_loses_nothing(tmp_path, when):
    """``bike-pin sweep`` on 2 local workers, one SIGKILLed while it warms up (``setup``: the plugin's
    broadcast fails) or once the first point is stored (``point``): one line on stderr, exit 0, every
    point computed and stored."""
    import signal
    import sys

    import psutil

    from bike_pin.backends import build_model
    from bike_pin.params import get_preset
    from bike_pin.studies import load_table
    from bike_pin.studies.sweeps import POINT_PROCESS_MODULE

    build_model(get_preset("seed"))  # the compiled model in the cache: the workers load it, as a user's do
    out = tmp_path / "s"
    argv = ["sweep", "propulsion", "--grid", "amplitude=0.3:0.36:0.02", "--duration", "3", "--switch-time", "2",
            "--workers", "2", "--out", str(out), "--json"]
    cli_proc = subprocess.Popen([sys.executable, "-m", "bike_pin", *argv], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, env=_env(), cwd=ROOT)
    killed, t0 = None, time.monotonic()
    try:
        while killed is None and cli_proc.poll() is None and time.monotonic() - t0 < 300:
            stored = list((out / "points").glob("pt-*.parquet")) if (out / "points").exists() else []
            if when == "setup" or stored:
                for worker in psutil.Process(cli_proc.pid).children():
                    try:  # a worker: a child of the command that runs a point process
                        busy = any(POINT_PROCESS_MODULE in " ".join(c.cmdline()) for c in worker.children())
                    except psutil.Error:
                        continue
                    if busy:
                        os.kill(worker.pid, signal.SIGKILL)
                        killed = worker.pid
                        break
            time.sleep(0.01)
        stdout, stderr = cli_proc.communicate(timeout=300)
    finally:
        if cli_proc.poll() is None:
            cli_proc.kill()
            cli_proc.communicate()
    assert killed is not None, stderr
    assert cli_proc.returncode == 0, stderr
    # (a cold cache's one-time build notice aside)
    stderr = "".join(line for line in stderr.splitlines(True) if not line.startswith("bike_pin: building the"))
    assert stderr.count("\n") == 1 and "Traceback" not in stderr, stderr
    assert f"a worker died (worker process {killed} was killed by signal 9)" in stderr, stderr
    summary = json.loads(stdout)
    assert summary["points"] == summary["computed"] == 4 and summary["lost"] == 0
    assert len(load_table(out)) == 4 and set(load_table(out)["status"]) == {"finished"}
