"""The numbers the generated pages print reproduce through ``bike-pin simulate`` (issue 22 item 7).

Each best gait of ``docs/gait_maps.md`` is printed with the ``bike-pin simulate`` command that
reruns it; this module parses the commands and the speeds printed beside them, reruns them through
the CLI, and compares the results to the printed digits (to the printed precision).  The same for
the simulated peak steer rate the page quotes, and for the steady speed of
``docs/steady_gaits.md``'s fastest seed gaits.
"""
from __future__ import annotations

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from bike_pin.simulation import SimulationResult

ROOT = Path(__file__).resolve().parents[1]
GAIT_MAPS = (ROOT / "docs" / "gait_maps.md").read_text()
STEADY = (ROOT / "docs" / "steady_gaits.md").read_text()

BEST = re.compile(r"Fastest stabilized gait: [^:]*: (\d+\.\d+) m/s at the switch, (\d+\.\d+) m/s at the end;"
                  r"[^`]*Reproduce: `([^`]+)`")
RATE = re.compile(r"\|delta_dot\| = (\d+\.\d+) rad/s during the gait \(simulated: `([^`]+)`")
#: Every other sentence quoting a gait's speed at the switch carries the command that reruns it.
QUOTED = re.compile(r"(\d+\.\d+) m/s at the switch \(reproduce: `([^`]+)`\)")
STEADY_BEST = re.compile(r"steady speed \*\*(\d+\.\d+) m/s\*\* after \d+ cycles[^\n]*\n\n(?:[^\n]*\n\n)?"
                         r"Reproduce the fastest: `([^`]+)`")


def simulate(cmd: str, *extra: str) -> dict:
    """Run a printed ``bike-pin simulate ...`` command (from the repository root, as the page says) with ``--json``."""
    argv = shlex.split(cmd)
    assert argv[:2] == ["bike-pin", "simulate"], cmd
    argv = [a for a in argv[2:] if a != "--json"]
    p = subprocess.run([sys.executable, "-m", "bike_pin", "simulate", *argv, "--json", *extra], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode in (0, 1), p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def decimals(s: str) -> int:
    return len(s.split(".")[1]) if "." in s else 0


def test_every_best_gait_of_the_gait_maps_has_a_command():
    n_best = GAIT_MAPS.count("Fastest stabilized gait:")
    assert n_best >= 1
    assert len(BEST.findall(GAIT_MAPS)) == n_best


@pytest.mark.parametrize("case", BEST.findall(GAIT_MAPS), ids=lambda c: c[2].split("simulate ")[1][:60])
def test_the_gait_maps_best_gaits_reproduce(case):
    v_switch, v_end, cmd = case
    s = simulate(cmd)
    assert s["status"] == "finished"
    assert f"{s['speed_at_switch']:.{decimals(v_switch)}f}" == v_switch
    assert f"{s['final_speed']:.{decimals(v_end)}f}" == v_end


def test_every_quoted_speed_at_the_switch_has_a_command_or_is_a_best_gait():
    # each "X m/s at the switch" of the page is a best gait's (BEST, with its command), a sentence's with its
    # reproduce command (QUOTED), the steer-rate sentence's (RATE) or the seed's default gait
    quoted = len(re.findall(r"\d+\.\d+ m/s at the switch", GAIT_MAPS))
    assert len(QUOTED.findall(GAIT_MAPS)) >= 8
    assert quoted == len(BEST.findall(GAIT_MAPS)) + len(QUOTED.findall(GAIT_MAPS)) + len(RATE.findall(GAIT_MAPS))


@pytest.mark.parametrize("case", QUOTED.findall(GAIT_MAPS), ids=lambda c: c[1].split("simulate ")[1][:60] or "seed")
def test_the_gait_maps_quoted_gaits_reproduce(case):
    v_switch, cmd = case
    s = simulate(cmd)
    assert f"{s['speed_at_switch']:.{decimals(v_switch)}f}" == v_switch


def test_the_quoted_steer_rate_is_the_simulated_one(tmp_path):
    found = RATE.findall(GAIT_MAPS)
    assert found, "the page quotes no simulated steer rate"
    for rate, cmd in found:
        npz = tmp_path / "run.npz"
        s = simulate(cmd, "--out", str(npz))
        res = SimulationResult.load(npz)
        gait = res.t <= s["settings"]["switch_time"]
        peak = float(np.max(np.abs(res.speed("delta")[gait])))
        assert f"{peak:.{decimals(rate)}f}" == rate
        # and it is not the command's rate 2 pi delta_a / T
        st = s["settings"]
        assert abs(peak - 2 * np.pi * st["amplitude"] * st["frequency"]) > 10 ** -decimals(rate)


def test_printed_gait_settings_carry_the_grid_digits():
    # no setting of a reproduce command is rounded to fewer digits than the grid has (e.g. 0.537 for 0.536842105263)
    for _, _, cmd in BEST.findall(GAIT_MAPS):
        for flag in ("--amplitude", "--frequency", "--roll-rate", "--max-lean-torque"):
            m = re.search(rf"{flag} (-?[\d.]+)", cmd)
            if m:
                v = float(m.group(1))
                assert m.group(1) == f"{v:.12g}"
                assert f"{v:.12g}" in GAIT_MAPS.split(cmd)[0].rsplit("Fastest stabilized gait:", 1)[1]


@pytest.mark.parametrize("case", [c for c in STEADY_BEST.findall(STEADY) if "--params" not in c[1]][:1],
                         ids=lambda c: c[1].split("simulate ")[1][:60])
def test_the_steady_gaits_fastest_seed_gait_reproduces(case):
    v, cmd = case
    s = simulate(cmd)
    assert s["status"] == "steady"
    assert f"{s['steady_speed']:.{decimals(v)}f}" == v


def test_the_two_benchmark_routes_differ_by_the_fields_the_page_names():
    """Swap the fields docs/bicycles.md names into the preset: its weave speed becomes bicycleparameters'."""
    import dataclasses

    from bike_pin.backends import build_model
    from bike_pin.linear import linearize, open_loop_mode_sweep
    from bike_pin.params import resolve_params
    from bike_pin.reports.bicycles import GRID

    text = (ROOT / "docs" / "bicycles.md").read_text()
    m = re.search(r"`--params meijaard2007` .*? weave speed of (\d+\.\d+) m/s.*?"
                  r"`--params bicycleparameters:Benchmark` gives (\d+\.\d+) and", text)
    assert m, "docs/bicycles.md does not compare the two routes"
    fields = re.findall(r"`front_frame\.inertia\[(\d)\]\[(\d)\]` ([\d.]+) \(meijaard2007\) against ([\d.]+)", text)
    assert fields
    pre = resolve_params("meijaard2007")
    inertia = np.array(pre.front_frame.inertia, float)
    sign = np.sign(inertia)
    for i, j, a, b in fields:
        i, j = int(i), int(j)
        assert abs(inertia[i][j]) == float(a)
        inertia[i][j] = inertia[j][i] = sign[i][j] * float(b)
    swapped = pre.replace(front_frame=dataclasses.replace(pre.front_frame, inertia=inertia.tolist()))

    def weave(p):
        sweep = open_loop_mode_sweep(linearize(build_model(p)), GRID)
        return next(c["speed"] for c in sweep.crossings if c["mode"] == "weave" and c["direction"] == "stabilizes")

    assert f"{weave(pre):.7f}" == m.group(1)
    assert f"{weave(swapped):.7f}" == m.group(2)
    assert m.group(1) != m.group(2)
