import math

import numpy as np
import pytest

from bike_pin.params import (PRESETS, Body, Geometry, InertiaWarning, ParameterError, Rider, UnknownPresetError,
                             Wheel, dump_params_toml, get_preset, load_params, params_from_dict, seed)


@pytest.mark.parametrize(
    "name, mass, wheelbase, trail, com_height",
    [
        # seed Table 1: 2 + 15 + 4 + 3 + 40 kg; mass centre height sum(m z)/m = 59.95/64
        ("seed", 64.0, 1.02, 0.08, 59.95 / 64.0),
        # Meijaard et al. 2007 Table 1: 2 + 85 + 4 + 3 kg; total mass centre z_T = -1.0786/... (z down)
        ("meijaard2007", 94.0, 1.02, 0.08, (2 * 0.3 + 85 * 0.9 + 4 * 0.7 + 3 * 0.35) / 94.0),
    ],
)
def test_preset_fingerprint(name, mass, wheelbase, trail, com_height):
    p = get_preset(name)
    assert p.total_mass == pytest.approx(mass, rel=1e-12)
    assert p.geometry.wheelbase == wheelbase
    assert p.geometry.trail == trail
    assert p.total_com[2] == pytest.approx(com_height, rel=1e-12)


def test_presets_geometry():
    assert get_preset("seed").geometry.head_angle == pytest.approx(math.atan(3.0))
    assert get_preset("meijaard2007").geometry.steer_tilt == pytest.approx(math.pi / 10)
    assert get_preset("seed").has_rider and not get_preset("meijaard2007").has_rider


def test_meijaard_frame_conversion():
    # z down -> z up flips z and the xz product of inertia
    p = get_preset("meijaard2007")
    assert p.rear_frame.com == (0.3, 0.0, 0.9)
    assert p.rear_frame.inertia[0][2] == -2.4
    assert p.front_frame.inertia[0][2] == pytest.approx(0.00756)


def test_seed_front_frame_sign():
    assert seed().front_frame.inertia[0][2] == pytest.approx(0.0162)
    assert seed(-0.0162).front_frame.inertia[0][2] == pytest.approx(-0.0162)


def test_unknown_preset_lists_valid():
    with pytest.raises(UnknownPresetError, match="valid presets: meijaard2007, seed"):
        get_preset("nope")


@pytest.mark.parametrize("kwargs, match", [
    (dict(radius=0.0, mass=1, inertia_diametral=0.1, inertia_axial=0.2), "radius must be > 0"),
    (dict(radius=0.3, mass=-1, inertia_diametral=0.1, inertia_axial=0.2), "mass must be > 0"),
    (dict(radius=0.3, mass=1, inertia_diametral=float("nan"), inertia_axial=0.2), "finite"),
    (dict(radius=0.3, mass=1, inertia_diametral=-0.1, inertia_axial=0.2), "positive semi-definite"),
])
def test_wheel_validation(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        Wheel(**kwargs)


def test_body_validation():
    with pytest.raises(ParameterError, match="symmetric"):
        Body(1.0, (0, 0, 0), ((1, 0.5, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(ParameterError, match="3 entries"):
        Body(1.0, (0, 0), ((1, 0, 0), (0, 1, 0), (0, 0, 1)))
    with pytest.raises(ParameterError, match="head_angle must be in"):
        Geometry(1.0, 0.1, 2.0)


def test_triangle_inequality_warns_only():
    with pytest.warns(InertiaWarning, match="triangle inequality"):
        r = Rider(40.0, (0.3, 0, 1.2), ((20, 0, 0), (0, 0, 0), (0, 0, 0)), (0.3, 0, 0.7))
    # accepted as given, not rejected
    np.testing.assert_array_equal(r.inertia_matrix, np.diag([20.0, 0.0, 0.0]))


def test_frozen():
    p = get_preset("seed")
    with pytest.raises(Exception):
        p.gravity = 1.0


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_toml_round_trip(tmp_path, name):
    p = get_preset(name)
    f = tmp_path / "p.toml"
    f.write_text(dump_params_toml(p))
    q = load_params(f)
    assert q.to_dict() == p.to_dict()


def test_example_file_is_the_seed():
    from pathlib import Path

    p = load_params(Path(__file__).parent.parent / "examples" / "params.toml")
    s = get_preset("seed")
    d1, d2 = p.to_dict(), s.to_dict()
    d1.pop("name"), d2.pop("name")
    assert d1 == d2


def test_toml_errors(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_text("this is = = not toml")
    with pytest.raises(ParameterError, match="not valid TOML"):
        load_params(f)
    with pytest.raises(ParameterError, match="cannot read"):
        load_params(tmp_path / "missing.toml")
    d = get_preset("seed").to_dict()
    d["rear_wheel"]["radius"] = -1
    with pytest.raises(ParameterError, match=r"\[rear_wheel\] radius must be > 0"):
        params_from_dict(d)
    d = get_preset("seed").to_dict()
    del d["front_frame"]
    with pytest.raises(ParameterError, match=r"missing section \[front_frame\]"):
        params_from_dict(d)
    d = get_preset("seed").to_dict()
    d["rider"]["colour"] = 1
    with pytest.raises(ParameterError, match="unknown key"):
        params_from_dict(d)
