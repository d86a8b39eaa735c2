"""Sweeps on a real Dask LocalCluster: resumable Parquet table, killed workers, Ctrl-C, acceptance command."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import bike_pin as bp
from bike_pin.scenarios import run
from bike_pin.studies import SweepError, latin_hypercube, load_table, parse_grid, parse_ranges, scenario_options
from bike_pin.studies.sweeps import (
    PLUGIN_NAME,
    POINT_PROCESS_MODULE,
    PointProcessDied,
    SweepOptions,
    make_points,
    resolve_param_sets,
)

ROOT = Path(__file__).resolve().parents[1]
#: Short runs: a 2 s gait, then 1 s of io-phi-rho (the tests check the engine, not the gait).
SHORT = {"duration": 3.0, "switch_time": 2.0}
ROW_RESULTS = ("status", "speed_at_switch", "final_speed", "max_abs_phi_r", "max_abs_rho", "max_abs_delta",
               "work_inputs", "energy_balance_error")


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = str(ROOT) + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _cli(*argv, **kw):
    return subprocess.run([sys.executable, "-m", "bike_pin", *argv], capture_output=True, text=True,
                          env=_env(), cwd=ROOT, **kw)


def is_worker_process(pid):
    """Whether ``pid`` is a live Dask worker process (a multiprocessing spawn of a LocalCluster)."""
    import psutil

    try:
        return "spawn_main" in " ".join(psutil.Process(pid).cmdline())
    except psutil.Error:
        return False


@pytest.fixture()
def cluster():
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as c, \
            Client(c) as client:
        yield client


def test_grid_and_range_parsing():
    g = parse_grid("propulsion", ["amplitude=0.3:0.5:0.1", "feedforward=false,true", "steer-kp=100"])
    assert g == {"amplitude": [0.3, 0.4, 0.5], "feedforward": [False, True], "steer_kp": [100.0]}
    assert parse_ranges("propulsion", ["roll_rate=-0.2:0.2"]) == {"roll_rate": (-0.2, 0.2)}
    with pytest.raises(SweepError, match="has no option 'amplitud'; valid: .*amplitude"):
        parse_grid("propulsion", ["amplitud=0.3:0.5:0.1"])
    with pytest.raises(SweepError, match="A <= B and STEP > 0"):
        parse_grid("propulsion", ["amplitude=0.5:0.3:0.1"])
    with pytest.raises(SweepError, match="NAME=A:B:STEP"):
        parse_grid("propulsion", ["amplitude=0.3:0.5"])
    with pytest.raises(SweepError, match="true or false"):
        parse_grid("propulsion", ["feedforward=maybe"])
    with pytest.raises(SweepError, match="A < B"):
        parse_ranges("propulsion", ["amplitude=0.5:0.5"])
    with pytest.raises(SweepError, match="unknown scenario 'walk'; valid: free, propulsion"):
        scenario_options("walk")
    assert {"max_steer_torque", "max_lean_torque", "amplitude"} <= set(scenario_options("propulsion"))


def test_latin_hypercube_is_seeded_and_stratified():
    box = {"amplitude": (0.2, 0.6), "frequency": (0.5, 2.0)}
    a = latin_hypercube(box, 16, seed=3)
    assert a == latin_hypercube(box, 16, seed=3)
    assert a != latin_hypercube(box, 16, seed=4)
    for name, (lo, hi) in box.items():
        x = np.array([p[name] for p in a])
        # one sample in each of the 16 equal strata of every dimension
        assert sorted(np.floor((x - lo) / (hi - lo) * 16).astype(int)) == list(range(16))


def test_point_keys_are_stable_and_cover_params_and_defaults():
    ps = resolve_param_sets(["seed"])
    p1 = make_points("propulsion", ps, [{"amplitude": 0.4}])
    p2 = make_points("propulsion", ps, [{}])  # amplitude 0.4 is the default: the same run
    again = make_points("propulsion", resolve_param_sets(["seed"]), [{"amplitude": 0.4}])
    assert p1[0].key == p2[0].key == again[0].key
    assert make_points("propulsion", ps, [{"amplitude": 0.41}])[0].key != p1[0].key
    assert make_points("propulsion", resolve_param_sets(["meijaard2007"]), [{}])[0].key != p1[0].key
    assert make_points("circle", ps, [{}])[0].key != p1[0].key
    # an integer and the same float are one point; an unknown option is an error
    assert make_points("propulsion", ps, [{"steer_kp": 100}])[0].key == p1[0].key
    with pytest.raises(SweepError, match="no option 'amplitud'"):
        make_points("propulsion", ps, [{"amplitud": 0.4}])


def test_local_cluster_sweep_resume_and_rows_equal_single_runs(cluster, tmp_path):
    grid = parse_grid("propulsion", ["amplitude=0.3:0.4:0.1", "frequency=1:1.5:0.5"])
    # two parameter sets: the meijaard2007 bicycle has no rider, so its points are error rows
    table = bp.sweep("propulsion", ["seed", "meijaard2007"], grid=grid, fixed=SHORT, out=tmp_path, client=cluster)
    s = table.attrs["summary"]
    assert (s["points"], s["computed"], s["resumed"], s["not_finished"], s["lost"]) == (8, 8, 0, 4, 0)
    assert s["failed"] == s["not_finished_by_status"].get("failed", 0)
    bad = table[table["params"] == "meijaard2007"]
    assert set(bad["status"]) == {"error"} and bad["message"].str.contains("no lean hinge").all()
    good = table[table["params"] == "seed"]
    assert set(good["status"]) == {"finished"}
    # 2 s of gait leave the bicycle far below the io-phi-rho critical speed: nothing counts as stabilized
    from bike_pin.analysis import critical_speeds

    np.testing.assert_allclose(good["critical_speed"], critical_speeds("seed")["io-phi-rho"]["v_c"], rtol=1e-12)
    assert (good["speed_at_switch"] < good["critical_speed"]).all() and not good["stabilized"].any()
    assert len({w for w in good["worker"]}) == 2  # both worker processes ran points
    # each worker built each parameter set's model once, however many points it ran: in its warm-up
    # (bike_pin.studies.sweeps.worker.warm_points: every parameter set of the sweep, before the first point)
    builds = cluster.run(lambda dask_worker: dask_worker.plugins[PLUGIN_NAME].builds)
    assert list(builds.values()) == [table["params"].nunique()] * len(builds)  # per parameter set, not per point
    assert sum(builds.values()) < len(table)
    # a row is the single run of its settings
    row = good[(good["amplitude"] == 0.3) & (good["frequency"] == 1.5)].iloc[0]
    _, single = run("propulsion", "seed", amplitude=0.3, frequency=1.5, **SHORT)
    assert row["speed_at_switch"] == single["speed_at_switch"]
    assert row["final_speed"] == single["final_speed"]
    assert row["max_abs_phi_r"] == single["max_abs"]["phi_r"]
    # the table is stored, compacted, and a rerun computes nothing
    assert len(list((tmp_path / "points").glob("*.parquet"))) == 1
    again = bp.sweep("propulsion", ["seed", "meijaard2007"], grid=grid, fixed=SHORT, out=tmp_path, client=cluster)
    s2 = again.attrs["summary"]
    assert (s2["computed"], s2["resumed"]) == (0, 8)
    assert list(again["key"]) == list(table["key"])
    np.testing.assert_array_equal(again["final_speed"].to_numpy(), table["final_speed"].to_numpy())
    # extending the grid computes only the new points
    more = parse_grid("propulsion", ["amplitude=0.3:0.5:0.1", "frequency=1:1.5:0.5"])
    s3 = bp.sweep("propulsion", ["seed"], grid=more, fixed=SHORT, out=tmp_path, client=cluster).attrs["summary"]
    assert (s3["points"], s3["computed"], s3["resumed"]) == (6, 2, 4)


def test_killed_worker_loses_no_finished_point(cluster, tmp_path):
    grid = parse_grid("propulsion", ["amplitude=0.3:0.45:0.05", "frequency=1:1.5:0.5"])
    import psutil

    pids = set(cluster.run(os.getpid).values())
    seen, killed, victim_children = [], [], []

    def on_result(row):
        seen.append(row["key"])
        if not killed:
            # the other worker has not reported yet: it is in the middle of its first point, in its point process
            done_by = int(row["worker"].rsplit(":", 1)[1])
            victim, = pids - {done_by}
            victim_children.extend(psutil.Process(victim).children())
            os.kill(victim, signal.SIGKILL)
            killed.append(victim)

    table = bp.sweep("propulsion", ["seed"], grid=grid, fixed=SHORT, out=tmp_path, client=cluster,
                     on_result=on_result)
    s = table.attrs["summary"]
    assert killed and s["points"] == 8 and s["lost"] == 0 and s["computed"] == 8
    # the victim's point process, computing when its worker died, did not stay behind as an orphan
    from bike_pin.studies.sweeps.point_process import WATCH_INTERVAL

    time.sleep(3 * WATCH_INTERVAL)
    assert victim_children and not any(c.is_running() and c.status() != psutil.STATUS_ZOMBIE
                                       for c in victim_children)
    workers_now = set(cluster.run(os.getpid).values())  # the survivor and the victim's restarted successor
    assert killed[0] not in workers_now
    # an orphan is a point process whose worker is gone (reparented to init or a subreaper); the point
    # processes of other sweeps on the machine (a parallel test run) have their living worker as parent
    orphans = [p for p in psutil.process_iter(["cmdline"])
               if POINT_PROCESS_MODULE in " ".join(p.info["cmdline"] or [])
               and p.ppid() not in workers_now and not is_worker_process(p.ppid())
               and p.status() != psutil.STATUS_ZOMBIE]
    assert not orphans
    assert not set(table["status"]) & {"lost", "error"}  # every point ran to its physical end
    stored = load_table(tmp_path)
    assert set(seen) == set(stored["key"]) == set(table["key"])
    # the killed process finished nothing after the kill; its point was run again elsewhere
    ran_by = table["worker"].str.rsplit(":", n=1).str[1].astype(int)
    assert (ran_by == killed[0]).sum() <= 1


def test_points_run_in_a_point_process_of_each_worker_with_the_same_rows(cluster, tmp_path):
    import psutil

    grid = {"amplitude": [0.3, 0.4], "frequency": [1.0]}
    iso = bp.sweep("propulsion", ["seed"], grid=grid, fixed=SHORT, out=tmp_path / "iso", client=cluster)
    children = cluster.run(lambda: [" ".join(c.cmdline()) for c in psutil.Process().children()])
    with_child = [a for a, cmds in children.items() if any(POINT_PROCESS_MODULE in c for c in cmds)]
    ran_on = set(iso["worker"])
    pids = cluster.run(os.getpid)
    # every worker's point process was started and warmed up by the plugin's setup (worker.warm_point);
    # the rows name the worker, not the child
    assert len(with_child) == len(pids) == 2
    assert ran_on <= {f"{os.uname().nodename}:{pids[a]}" for a in with_child}
    # the models were built in the point processes (by the warm-up), once per worker, and counted by its plugin
    builds = cluster.run(lambda dask_worker: dask_worker.plugins[PLUGIN_NAME].builds)
    assert sorted(builds[a] for a in with_child) == [1] * len(with_child)

    def point_processes():
        return cluster.run(lambda: sorted(c.pid for c in psutil.Process().children()
                                          if POINT_PROCESS_MODULE in " ".join(c.cmdline())))

    # the next sweep on this client adopts them, with their models: nothing is started or built again
    before = point_processes()
    bp.sweep("propulsion", ["seed"], grid={"amplitude": [0.35, 0.45]}, fixed=SHORT, out=tmp_path / "iso2",
             client=cluster)
    after = point_processes()
    builds = cluster.run(lambda dask_worker: dask_worker.plugins[PLUGIN_NAME].builds)
    assert with_child and all(after[a] == before[a] and builds[a] == 0 for a in with_child)
    thread = bp.sweep("propulsion", ["seed"], grid=grid, fixed=SHORT, out=tmp_path / "thread", client=cluster,
                      isolate=False)
    assert not any(point_processes().values())  # a sweep in the worker threads ends them
    assert list(thread["key"]) == list(iso["key"])
    for col in ("final_speed", "speed_at_switch", "max_abs_phi_r", "peak_tau_rho", "work_inputs"):
        np.testing.assert_array_equal(thread[col].to_numpy(), iso[col].to_numpy())


def test_the_local_cluster_of_a_sweep_runs_with_the_engine_settings():
    import dask

    from bike_pin.studies.sweeps import ENGINE_CONFIG, start_client

    client, cluster = start_client(1, None)
    try:
        got = client.run(lambda: {k: dask.config.get(k) for k in ENGINE_CONFIG})
        assert list(got.values()) == [ENGINE_CONFIG]
        assert ENGINE_CONFIG["distributed.admin.tick.interval"] != dask.config.get("distributed.admin.tick.interval")
    finally:
        client.close()
        cluster.close()


def test_a_point_process_that_dies_loses_its_point_and_is_replaced():
    import threading

    from bike_pin.studies.sweeps import ModelCache

    cache = ModelCache(isolate=True)
    # a run of seconds (the numpy backend), to be killed in the middle
    point, = make_points("propulsion", resolve_param_sets(["seed"]), [{"duration": 60.0, "switch_time": 12.0}],
                         backend="numpy")
    try:
        first = cache.run(make_points("propulsion", resolve_param_sets(["seed"]), [SHORT])[0])
        assert first["status"] == "finished" and cache.builds == 1
        proc, = cache._idle
        threading.Timer(1.0, proc.proc.kill).start()
        # no row (a stored "error" row would never be recomputed): the engine counts the point lost
        with pytest.raises(PointProcessDied, match=r"point process died \(signal 9\)"):
            cache.run(point)
        assert not cache._idle  # the dead process is not reused
        again = cache.run(make_points("propulsion", resolve_param_sets(["seed"]), [SHORT])[0])
        assert again["final_speed"] == first["final_speed"]  # a new point process took over
        assert cache._idle[0].proc.pid != proc.proc.pid
        # an idle one killed from outside is replaced before it is given a point
        idle, = cache._idle
        idle.proc.kill()
        idle.proc.wait()
        assert cache.run(make_points("propulsion", resolve_param_sets(["seed"]), [SHORT])[0])["status"] == "finished"
        assert cache._idle[0] is not idle
    finally:
        cache.close()
    assert proc.proc.poll() is not None and not cache._idle


def test_sigint_of_the_cli_keeps_finished_points_and_rerun_resumes(tmp_path):
    argv = ["sweep", "propulsion", "--grid", "amplitude=0.3:0.48:0.02", "--duration", "3", "--switch-time", "2",
            "--workers", "2", "--out", str(tmp_path), "--quiet"]
    proc = subprocess.Popen([sys.executable, "-m", "bike_pin", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=_env(), cwd=ROOT, start_new_session=True)
    points = tmp_path / "points"
    t0 = time.monotonic()
    while time.monotonic() - t0 < 300 and proc.poll() is None:
        if points.exists() and len(list(points.glob("pt-*.parquet"))) >= 2:
            break
        time.sleep(0.02)
    assert proc.poll() is None, proc.communicate()
    os.killpg(proc.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground process group
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "rerun the same command to resume" in err
    kept = load_table(tmp_path)
    assert 2 <= len(kept) < 10
    assert "interrupted" not in set(kept["status"])  # interrupted runs are not stored as results
    r = _cli(*argv, "--json", timeout=600)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["points"] == 10 and d["resumed"] == len(kept) and d["computed"] == 10 - len(kept)


def test_sweep_options_have_the_cli_bounds_and_the_api_checks_through_them(tmp_path, capsys):
    from bike_pin.cli import build_parser

    parser = build_parser()
    for flag, name, bad in (("--workers", "workers", "300"), ("--samples", "samples", "0"), ("--seed", "seed", "-1")):
        with pytest.raises(SystemExit, match="2"):
            parser.parse_args(["sweep", "free", "--out", str(tmp_path), flag, bad])
        assert f"{flag}: must be {SweepOptions.spec(name).range_text()}, got '{bad}'" in capsys.readouterr().err
    out = tmp_path / "sw"
    with pytest.raises(SweepError, match=r"--workers must be >= 0 and <= 256 \(option workers\), got 300"):
        bp.sweep("free", grid={"speed": [4.0]}, out=out, workers=300)
    with pytest.raises(SweepError, match=r"--seed must be >= 0 and <= 4294967295 \(option seed\), got -1"):
        bp.sweep("free", samples=2, seed=-1, ranges={"speed": (4.0, 5.0)}, out=out)
    with pytest.raises(SweepError, match=r"--samples must be >= 1 and <= 1000000 \(option samples\), got 0"):
        latin_hypercube({"speed": (4.0, 5.0)}, 0, seed=1)
    with pytest.raises(SweepError, match="--backend .*must be one of compiled, numpy; got 'fortran'"):
        bp.sweep("free", grid={"speed": [4.0]}, out=out, workers=0, backend="fortran")
    with pytest.raises(SweepError, match="give either --scheduler or --workers, not both"):
        SweepOptions(workers=1, scheduler="tcp://h:1")
    assert not out.exists()  # checked before any work


def test_cli_errors_are_one_line(tmp_path):
    r = _cli("sweep", "propulsion", "--grid", "amplitude=1:0:0.1", "--out", str(tmp_path))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "A <= B" in r.stderr
    r = _cli("sweep", "propulsion", "--out", str(tmp_path))
    assert r.returncode == 2 and "give --grid" in r.stderr
    r = _cli("sweep", "propulsion", "--samples", "4", "--range", "amplitude=0.3:0.5", "--out", str(tmp_path))
    assert r.returncode == 2 and "need a seed" in r.stderr


def test_latin_hypercube_sweep_in_process_with_plot(tmp_path):
    table = bp.sweep("propulsion", samples=4, seed=1, ranges={"amplitude": (0.3, 0.5), "roll_rate": (-0.2, 0.2)},
                     fixed=SHORT, out=tmp_path, workers=0)
    assert table.attrs["summary"]["computed"] == 4
    assert table["amplitude"].between(0.3, 0.5).all() and table["roll_rate"].between(-0.2, 0.2).all()
    from bike_pin.reports.maps import plot_gait_map

    info = plot_gait_map(table, tmp_path / "map.png")
    assert (info["x"], info["y"], info["points"]) == ("amplitude", "roll_rate", 4)
    assert (tmp_path / "map.png").stat().st_size > 10_000
    with pytest.raises(SweepError, match="two swept settings"):
        plot_gait_map(table.iloc[:1], tmp_path / "one.png")


@pytest.mark.slow
def test_acceptance_command_default_row_equals_single_run(tmp_path):
    argv = ["sweep", "propulsion", "--grid", "amplitude=0.3:0.5:0.1", "--grid", "frequency=1:1.5:0.5",
            "--workers", "2", "--out", str(tmp_path), "--json"]
    r = _cli(*argv, timeout=1200)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert {"points", "computed", "resumed", "failed", "wall_s", "table"} <= set(d)
    assert (d["points"], d["computed"], d["resumed"]) == (6, 6, 0)
    row, = [t for t in d["table"] if t["amplitude"] == 0.4 and t["frequency"] == 1.0]
    s = _cli("simulate", "propulsion", "--json", timeout=600)
    assert s.returncode == 0, s.stderr
    single = json.loads(s.stdout)
    assert row["status"] == single["status"] == "finished"
    assert row["speed_at_switch"] == single["speed_at_switch"]
    assert row["final_speed"] == single["final_speed"]
    assert row["max_abs_phi_r"] == single["max_abs"]["phi_r"] and row["max_abs_rho"] == single["max_abs"]["rho"]
    assert row["work_inputs"] == single["work_inputs"]
    assert row["energy_balance_error"] == single["max_energy_balance_error"]
    assert row["stabilized"] is True
    again = json.loads(_cli(*argv, timeout=600).stdout)
    assert (again["computed"], again["resumed"]) == (0, 6)
    assert [t["key"] for t in again["table"]] == [t["key"] for t in d["table"]]


def _free_port():
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_existing_cluster_from_dask_scheduler_and_dask_worker(tmp_path):
    """The recipe of docs/site/sweeps.md: `dask scheduler`, `dask worker`, then `bike-pin sweep --scheduler`."""
    dask = str(Path(sys.executable).with_name("dask"))
    if not Path(dask).exists():
        pytest.skip("the dask command is not installed next to this Python")
    port = _free_port()
    addr = f"tcp://127.0.0.1:{port}"
    procs = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                               "--no-dashboard"], env=_env(), cwd=tmp_path,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)]
    # the workers' environment of docs/site/sweeps.md: the engine settings of a local sweep
    tuned = {"DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False", "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "200ms",
             "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL": "5s",
             "DASK_DISTRIBUTED__WORKER__MEMORY__MONITOR_INTERVAL": "1s"}
    try:
        procs.append(subprocess.Popen([dask, "worker", addr, "--nworkers", "2", "--nthreads", "1",
                                       "--no-dashboard"], env={**_env(), **tuned}, cwd=tmp_path,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client

        from bike_pin.studies.sweeps import ENGINE_CONFIG

        with Client(addr, timeout=60) as c:
            c.wait_for_workers(2, timeout=120)
            import dask as dask_config

            configs = c.run(lambda: {k: dask_config.config.get(k) for k in ENGINE_CONFIG})
            assert list(configs.values()) == [ENGINE_CONFIG] * 2
        r = _cli("sweep", "propulsion", "--grid", "amplitude=0.3:0.4:0.1", "--duration", "3", "--switch-time", "2",
                 "--scheduler", addr, "--out", str(tmp_path / "out"), "--json", timeout=600)
        assert r.returncode == 0, r.stderr
        d = json.loads(r.stdout)
        assert (d["points"], d["computed"], d["failed"]) == (2, 2, 0)
        assert all(t["status"] == "finished" for t in d["table"])
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


BP_DATA = ROOT / "tests" / "data" / "bicycleparameters"


def test_bicycleparameters_sets_are_keyed_by_their_full_contents_and_pickle():
    import pickle

    from bike_pin.params import params_from_dict, resolve_params

    spec = "bicycleparameters:Browser+Jason"
    lean, = resolve_param_sets([spec], bp_data=BP_DATA, lean_rider=True)
    rigid, = resolve_param_sets([spec], bp_data=BP_DATA)
    assert lean.key != rigid.key and lean.spec == spec + " --lean-rider" and rigid.spec == spec
    # the set a worker rebuilds from the pickled point is the one the client resolved (to the key's rounding)
    from bike_pin.util.jsonable import to_jsonable as _jsonable

    expected = resolve_params(spec, bp_data=BP_DATA, lean_rider=True)
    pt, = make_points("propulsion", [lean], [{}])
    got = pickle.loads(pickle.dumps(pt))
    rebuilt = params_from_dict(got.pset.data, name=got.pset.name)
    assert rebuilt.name == expected.name and rebuilt.rider is not None

    def flat(o):
        if isinstance(o, dict):
            return [x for k in sorted(o) for x in flat(o[k])]
        if isinstance(o, (list, tuple)):
            return [x for v in o for x in flat(v)]
        return [o]

    a, b = flat(_jsonable(rebuilt.to_dict())), flat(_jsonable(expected.to_dict()))
    assert [type(x) for x in a] == [type(x) for x in b]
    np.testing.assert_allclose([x for x in a if isinstance(x, float)], [x for x in b if isinstance(x, float)],
                               rtol=0, atol=1e-12)
    # bicycleparameters' round-off differs between imports in one process: still one set, one key
    again = resolve_param_sets([spec, spec], bp_data=BP_DATA, lean_rider=True)
    assert [p.key for p in again] == [lean.key]
    with pytest.raises(SweepError, match="bicycleparameters:NAME"):
        resolve_param_sets(["seed"], bp_data=BP_DATA)


def test_sweep_of_a_real_bicycle_on_a_cluster_equals_its_single_run(cluster, tmp_path):
    from bike_pin.params import params_from_dict, resolve_params

    fixed = {"duration": 0.5, "switch_time": 0.3}
    table = bp.sweep("propulsion", ["bicycleparameters:Browser+Jason"], grid={"amplitude": [0.3, 0.4]}, fixed=fixed,
                     out=tmp_path, client=cluster, bp_data=BP_DATA, lean_rider=True)
    assert table.attrs["summary"]["lost"] == 0 and set(table["params_name"]) == {"Browser+Jason (leaning)"}
    row = table[table["amplitude"] == 0.4].iloc[0]
    # the single run of the set the sweep keyed (the import rounded to IMPORT_DECIMALS), and of the import itself
    pset, = resolve_param_sets(["bicycleparameters:Browser+Jason"], bp_data=BP_DATA, lean_rider=True)
    params = params_from_dict(pset.data, name=pset.name)
    res, single = run("propulsion", params, amplitude=0.4, **fixed)
    assert row["status"] == res.status
    assert row["final_speed"] == pytest.approx(-params.rear_wheel.radius * res.speed("psi_r")[-1], rel=1e-12)
    assert row["max_abs_phi_r"] == pytest.approx(single["max_abs"]["phi_r"], rel=1e-12)
    raw = resolve_params("bicycleparameters:Browser+Jason", bp_data=BP_DATA, lean_rider=True)
    _, single_raw = run("propulsion", raw, amplitude=0.4, **fixed)
    assert row["max_abs_phi_r"] == pytest.approx(single_raw["max_abs"]["phi_r"], rel=1e-6)


def test_cli_sweep_and_gait_maps_take_bicycleparameters_specs(tmp_path):
    r = _cli("sweep", "propulsion", "--params", "bicycleparameters:Browser+Jason", "--bp-data", str(BP_DATA),
             "--lean-rider", "--grid", "amplitude=0.4", "--duration", "0.3", "--switch-time", "0.2", "--workers", "0",
             "--out", str(tmp_path / "s"), "--json")
    assert r.returncode == 0, r.stderr
    row, = json.loads(r.stdout)["table"]
    assert row["params"] == "bicycleparameters:Browser+Jason --lean-rider"
    assert row["params_name"] == "Browser+Jason (leaning)"
    r = _cli("sweep", "propulsion", "--bp-data", str(BP_DATA), "--grid", "amplitude=0.4", "--out", str(tmp_path))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "bicycleparameters:NAME" in r.stderr
    r = _cli("gait-maps", "--lean-rider", "--out", str(tmp_path), "--cache", str(tmp_path / "c"))
    assert r.returncode == 2 and r.stderr.count("\n") == 1 and "--real-params" in r.stderr
