"""The gait-maps page: steer-loop response used in its text, figures and numbers current."""
import math
import re
from pathlib import Path

import numpy as np
import pytest

from bike_pin.studies.gait_maps import _axis, _maps, steer_loop_response

ROOT = Path(__file__).resolve().parents[1]


def test_steer_loop_response_is_the_transfer_function():
    # the steering-gait docstring: double pole at -10 1/s, at 1 Hz |H| = 1.15 and arg H = -13 deg
    gain, lag = steer_loop_response(100.0, 20.0, 1.0)
    assert gain == pytest.approx(1.151, abs=1e-3) and lag == pytest.approx(-12.8, abs=0.1)
    # far below the loop bandwidth the steer follows the command; far above it, it falls off as K_d / omega
    assert steer_loop_response(100.0, 20.0, 1e-4)[0] == pytest.approx(1.0, abs=1e-6)
    w = 2 * math.pi * 1e3
    assert steer_loop_response(100.0, 20.0, 1e3)[0] == pytest.approx(20.0 / w, rel=1e-3)


def test_maps_cover_the_seed_gait_and_the_issue_resolution():
    maps = {m["id"]: m for m in _maps(20, None)}
    af = maps["seed_amplitude_frequency"]["grid"]
    assert 0.4 in af["amplitude"] and 1.0 in af["frequency"]
    assert len(af["amplitude"]) * len(af["frequency"]) >= 400
    assert {-0.1, 0.1} <= set(maps["seed_roll_rate_amplitude"]["grid"]["roll_rate"])
    assert maps["seed_amplitude_frequency_limited"]["fixed"]["max_lean_torque"] > 0
    real = {m["id"]: m for m in _maps(3, "seed") if m["id"].startswith("real_")}
    assert set(real) == {"real_amplitude_frequency", "real_amplitude_frequency_limited", "real_roll_rate_amplitude",
                         "real_amplitude_frequency_rest", "real_amplitude_frequency_rest_limited",
                         "real_amplitude_high_frequency_rest", "real_amplitude_high_frequency_rest_limited"}
    # the real bicycle's roll-rate map holds a start from rest; its rest maps start there
    assert 0.0 in real["real_roll_rate_amplitude"]["grid"]["roll_rate"]
    assert real["real_amplitude_frequency_rest_limited"]["fixed"]["roll_rate"] == 0.0
    # the high-frequency maps go on where the ordinary frequency axis ends
    high = real["real_amplitude_high_frequency_rest"]["grid"]["frequency"]
    assert high[0] == max(real["real_amplitude_frequency_rest"]["grid"]["frequency"]) and high[-1] > high[0]
    np.testing.assert_allclose(_axis(0.2, 0.6, 5), [0.2, 0.3, 0.4, 0.5, 0.6])


def test_gait_maps_page_figures_exist():
    page = ROOT / "docs" / "gait_maps.md"
    if not page.exists():
        pytest.skip("docs/gait_maps.md not generated yet (bike-pin gait-maps --out docs)")
    text = page.read_text()
    figs = re.findall(r"\]\(([^)]+\.png)\)", text)
    assert len(figs) >= 5
    for fig in figs:
        assert (ROOT / "docs" / fig).exists(), fig


def test_outline_is_the_boundary_of_the_stabilized_cells():
    from bike_pin.studies.maps import _cell_edges, _outline_cells

    np.testing.assert_allclose(_cell_edges(np.array([0.0, 1.0, 3.0])), [-0.5, 0.5, 2.0, 4.0])

    class Axes:
        def add_collection(self, lc):
            self.segments = lc.get_segments()

    ex, ey = _cell_edges(np.arange(3.0)), _cell_edges(np.arange(2.0))
    S = np.array([[True, True, False], [False, True, False]])  # an L of three cells
    ax = Axes()
    _outline_cells(ax, ex, ey, S)
    length = sum(float(np.abs(np.diff(s, axis=0)).sum()) for s in ax.segments)
    assert len(ax.segments) == 8 and length == pytest.approx(8.0)  # perimeter of the L, unit cells
