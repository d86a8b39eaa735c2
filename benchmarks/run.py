"""`make bench`: timings of the dynamics and of whole runs -> benchmarks/results.json and the README table.

One process; every timing is a median over many calls after warm-up.
The README's performance table (between the ``perf:start`` / ``perf:end``
markers) is generated from ``results.json`` by this script.

``--sweep`` and ``--optimize`` (the optimal-gait study, minutes) measure one
entry each and keep the rest of ``results.json``; ``make bench`` keeps the
``optimize`` entry.  ``--runs`` measures the whole runs only (the ``simulate``
rows: integrations, the API and command-line runs, a minute or two) and
``--sweep-441`` the 441-point gait map only, ``--cruise-441`` the 441-point
steady-speed map only; ``--table`` only rewrites the
README's table from ``results.json`` (seconds, nothing measured);
``--no-readme`` leaves the README alone.  Every entry records the machine's
load when it was measured (``load_average``, ``uptime``): on a shared machine
the timings are only as good as that.

The measurements live beside this entry point: ``bench_dynamics.py`` (one evaluation of the
dynamics, every backend), ``bench_runs.py`` (whole runs), ``bench_sweep.py`` (the Dask sweep),
``bench_optimize.py`` (the optimal-gait study), ``bench_reference.py`` (the sympy reference);
``timing.py`` the timer and the machine record, ``report.py`` ``results.json`` and the table.
"""
from __future__ import annotations

import argparse
import json
import sys
import warnings
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
# the bike_pin of this checkout, whatever an installed (or editable) one points at
sys.path.insert(0, str(HERE.parent))

from bench_dynamics import bench_dynamics  # noqa: E402
from bench_optimize import bench_optimize  # noqa: E402
from bench_runs import bench_cruise_441, bench_runs, bench_sweep_441  # noqa: E402
from bench_sweep import bench_sweep  # noqa: E402
from report import add_entry, load_results, write_readme_table, write_results  # noqa: E402
from timing import BLOCKS, load, machine  # noqa: E402

from bike_pin.params import InertiaWarning  # noqa: E402

warnings.simplefilter("ignore", InertiaWarning)


def main(readme: bool = True) -> int:
    """Every measurement but the optimal-gait study (kept from ``results.json``), then the README table."""
    out = {"machine": machine(), "rhs_us": {}, "jacobian_us": {}, "build_s": {}, "agreement": {},
           "simulate": {}, "notes": {}}
    rng = np.random.default_rng(2026)
    bench_dynamics(out, rng)
    bench_runs(out)
    out["sweep"] = bench_sweep()
    out["sweep"]["load_average_after"] = load()["load_average"]
    out["sweep_441"] = bench_sweep_441()
    out["cruise_441"] = bench_cruise_441()
    out["machine"]["load_average_at_end"] = load()["load_average"]
    old = load_results()
    if "optimize" in old:
        # measured apart (`--optimize`, minutes): kept, not rerun
        out["optimize"] = old["optimize"]
    out["rhs_us_block_medians"] = BLOCKS
    if out["agreement"]:
        out["agreement"]["max_rel_error"] = max(v["max_rel_error"] for k, v in out["agreement"].items()
                                                if not k.startswith("compiled"))
    write_results(out)
    if readme:
        write_readme_table(out)
    print(json.dumps(out["rhs_us"], indent=1))
    print(json.dumps(out["simulate"], indent=1))
    return 0


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(prog="benchmarks/run.py", description=__doc__.split("\n\n")[0])
    what = p.add_mutually_exclusive_group()
    what.add_argument("--sweep", action="store_true",
                      help="measure the Dask sweep only (minutes); keep the rest of results.json")
    what.add_argument("--optimize", action="store_true",
                      help="measure one optimal-gait study only (minutes); keep the rest of results.json")
    what.add_argument("--runs", action="store_true",
                      help="measure the whole runs only (simulate, api, cli rows; a minute or two); keep the rest")
    what.add_argument("--sweep-441", action="store_true",
                      help="measure the 441-point gait map on 2 workers only (a minute or more); keep the rest")
    what.add_argument("--cruise-441", action="store_true",
                      help="measure the 441-point steady-speed map (cruise, road) on 2 workers only (minutes)")
    what.add_argument("--table", action="store_true",
                      help="only rewrite the README's performance table from results.json (nothing measured)")
    p.add_argument("--no-readme", action="store_true", help="leave README.md alone (results.json only)")
    return p.parse_args(argv)


def runs_only(readme: bool) -> int:
    """The ``simulate`` rows measured again; the rest of results.json kept."""
    res = load_results()
    out = {"notes": res.get("notes", {}), "simulate": {}}
    bench_runs(out)
    res["simulate"] = out["simulate"]
    res["notes"] = out["notes"]
    res.setdefault("machine", machine())
    res["machine"]["runs_load_average"] = load()["load_average"]
    res["machine"]["runs_uptime"] = load()["uptime"]
    write_results(res)
    if readme:
        write_readme_table(res)
    print(json.dumps(res["simulate"], indent=1))
    return 0


if __name__ == "__main__":
    args = parse_args()
    readme = not args.no_readme
    if args.sweep:
        raise SystemExit(add_entry("sweep", bench_sweep, readme=readme))
    if args.optimize:
        raise SystemExit(add_entry("optimize", bench_optimize, readme=readme))
    if args.sweep_441:
        raise SystemExit(add_entry("sweep_441", bench_sweep_441, readme=readme))
    if args.cruise_441:
        raise SystemExit(add_entry("cruise_441", bench_cruise_441, readme=readme))
    if args.runs:
        raise SystemExit(runs_only(readme))
    if args.table:
        write_readme_table(json.loads((HERE / "results.json").read_text()))
        raise SystemExit(0)
    raise SystemExit(main(readme))
