"""Conversion to and from `bicycleparameters` (Moore), the one place for frame signs.

bicycleparameters stores a bicycle as the benchmark parameters of Meijaard
et al. (2007): ``w, c, lam, g``, the rear wheel ``R`` (``rR, mR, IRxx,
IRyy``), the rear frame with the rigid rider ``B`` (``xB, zB, mB, IBxx,
IByy, IBzz, IBxz``), the front frame ``H`` and the front wheel ``F``, in
Meijaard's frame: origin at the rear contact point, **x forward, y right,
z down**.  bike_pin uses the seed's frame, **x forward, y left, z up**.  The
conversion, and nothing else, lives here:

1. points: ``(x, y, z) -> (x, -y, -z)``, so ``zB = -0.9`` (0.9 m above the
   ground, z down) becomes ``com = (xB, 0, 0.9)``;
2. inertia tensors: ``I -> D I D`` with ``D = diag(1, -1, -1)`` (a rotation
   by pi about x): the moments stay, ``I_xy`` and ``I_xz`` change sign,
   ``I_yz`` stays.  Forgetting it moves the benchmark's weave speed by ~6 %;
3. steer axis: Meijaard's tilt ``lam`` from the vertical is the seed's head
   angle ``alpha = pi/2 - lam`` above the horizontal; the trail ``c`` is
   the same length;
4. wheels: ``IRxx = IRzz`` diametral, ``IRyy`` axial (the same in both
   frames).

:func:`from_bicycleparameters` goes one way (a ``Bicycle`` or a dict of
benchmark parameters), :func:`to_benchmark_parameters` the other (a
leaning rider is frozen into the rear frame first: Meijaard's model has no
lean joint), so ``bicycleparameters.bicycle.benchmark_par_to_canonical(
to_benchmark_parameters(p))`` is the linear model of ``p``'s rigid-rider
limit.

Uncertainties.  The shipped files carry ``value+/-sigma``;
:func:`benchmark_parameters` keeps them as ``uncertainties.ufloat`` values
and :func:`import_bicycle` returns them beside the converted parameters
(``ImportedBicycle.benchmark``, ``.sigmas``), so that a user can propagate
them (e.g. sample ``nominal + sigma * N(0, 1)`` per entry and convert each
sample with :func:`from_bicycleparameters`).  The parameter dataclasses
themselves hold the nominal values.

A leaning rider (:func:`split_yeadon_rider`).  Meijaard's ``B`` holds the
rider rigidly.  With a rider measured for ``yeadon`` (bicycleparameters'
``add_rider``), the human's segments are split at the hips: the lean
hinge is the fore-aft axis through the midpoint of the two hip-joint
centres (yeadon's ``J1`` and ``K1`` origins, at the level ``Ls0`` of the
pelvis); the **lower body** (thighs, shanks and feet ``J1, J2, K1, K2``,
whose feet are on the pedals and whose thighs rest on the saddle) joins
the rear frame; the **upper body** above the hips (pelvis, thorax,
chest-head and both arms: ``P, T, C, A1, A2, B1, B2``) leans on the hinge.
Stated approximations: the arms lean with the trunk (the seed's rider too:
its lean is independent of the handlebars), the pelvis leans with the
trunk about the hip joints (a rider's lateral lean is shared between hips
and lumbar spine), and the body is rigid otherwise.  The masses, mass
centres and inertias are yeadon's own, so the split conserves the rider
exactly: freezing the lean gives back bicycleparameters' rigid rider
(tested).  Without yeadon segments, :func:`split_rider` splits a rigid
rider by Winter's head-arms-trunk fraction (a rougher, stated
approximation, with an explicit hinge).
"""
from __future__ import annotations

import contextlib
import copy
import functools
import importlib.util
import io
import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Dict, Mapping, Optional, Sequence, Tuple

import numpy as np

from .core import BicycleParams, Body, Geometry, Rider, Wheel, build_section
from .validation import ParameterError, number

#: Benchmark parameters every bicycle needs (Meijaard et al. 2007, Table 1).
BENCHMARK_KEYS = ("w", "c", "lam", "g", "rR", "mR", "IRxx", "IRyy", "xB", "zB", "mB", "IBxx", "IByy",
                  "IBzz", "IBxz", "xH", "zH", "mH", "IHxx", "IHyy", "IHzz", "IHxz", "rF", "mF", "IFxx", "IFyy")
#: Optional benchmark entries (lateral offsets and products that are zero for a symmetric bicycle,
#: and the wheels' IRzz / IFzz, equal to IRxx / IFxx for an axisymmetric wheel).
OPTIONAL_KEYS = ("yB", "yH", "IBxy", "IByz", "IHxy", "IHyz", "IRzz", "IFzz")
#: The spec prefix of :func:`resolve_spec`: ``bicycleparameters:NAME[+RIDER]``.
SPEC_PREFIX = "bicycleparameters:"
#: yeadon segments above the hips (lean with the upper body) and below (stay on the rear frame).
UPPER_SEGMENTS = ("P", "T", "C", "A1", "A2", "B1", "B2")
LOWER_SEGMENTS = ("J1", "J2", "K1", "K2")
#: Head, arms and trunk as a fraction of body mass (Winter, Biomechanics and Motor Control of Human
#: Movement, 4th ed., Table 4.1: HAT = 0.678), for :func:`split_rider`'s rough split.
HAT_FRACTION = 0.678
#: Rotation Meijaard frame (z down) <-> seed frame (z up), a rotation by pi about x; its own inverse.
D = np.diag([1.0, -1.0, -1.0])


def _require_bicycleparameters():
    try:
        import bicycleparameters  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError("bicycleparameters import needs the bicycleparameters package: "
                          "pip install bicycleparameters yeadon") from exc
    return bicycleparameters


@contextlib.contextmanager
def _quiet():
    """bicycleparameters prints progress and uncertainties warns about zero sigmas: keep stdout clean."""
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*std_dev==0.*")
        warnings.filterwarnings("ignore", category=RuntimeWarning)
        # yeadon uses numpy.matrix
        warnings.filterwarnings("ignore", category=PendingDeprecationWarning)
        warnings.filterwarnings("ignore", category=DeprecationWarning)
        yield


@functools.lru_cache(maxsize=None)
def _shipped_yeadon_densities() -> Dict[str, Dict[str, float]]:
    """yeadon's segmental density tables as its source defines them (never scaled by a Human).

    Read by executing ``yeadon/human.py`` afresh into a private module (not
    ``sys.modules``): the class attribute of the imported ``yeadon.Human`` may
    already carry the mass scaling of any Human built earlier in the process
    (see :func:`_fresh_yeadon_densities`).
    """
    spec = importlib.util.find_spec("yeadon.human")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return copy.deepcopy(module.Human.segmental_densities)


@contextlib.contextmanager
def _fresh_yeadon_densities():
    """Let the yeadon humans built inside start from yeadon's shipped densities.

    ``yeadon.Human.__init__`` scales the densities to the rider's measured mass
    (``Human.scale_human_by_mass``, yeadon 2.0.1 ``human.py``) by writing
    ``self.segmental_densities[key][segment] = density * massratio``; the dict
    is the *class* attribute, shared by every Human of the process.  A second
    Human therefore starts from the densities the first one scaled, its mass
    ratio is 1 within round-off instead of ``83.5 / mass``, and its segment
    masses, mass centres and inertias differ from the first in the last digits
    (Browser+Jason: ``mB`` 93.36000000000001, then 93.36).  Here the class gets
    a fresh copy of the shipped tables for the duration, and the previous
    tables are put back afterwards, so that every import computes the same
    numbers as the first one of a fresh process, and other users of yeadon
    see no change of ours.  A Human built inside keeps the tables it was
    scaled with as its own attribute (``pin_densities``), so that its later
    ``update()`` computes with them.
    """
    from yeadon import Human

    previous = Human.__dict__["segmental_densities"]
    tables = copy.deepcopy(_shipped_yeadon_densities())
    Human.segmental_densities = tables

    def pin_densities(human) -> None:
        if human is not None:
            human.segmental_densities = tables

    try:
        yield pin_densities
    finally:
        Human.segmental_densities = previous


# ---------------------------------------------------------------------------
# Values with uncertainty
# ---------------------------------------------------------------------------
def nominal(value) -> float:
    """The nominal value of a float or an ``uncertainties`` number."""
    return float(getattr(value, "nominal_value", value))


def sigma(value) -> float:
    """The standard deviation of an ``uncertainties`` number (0 for a float).

    The same quantity as ``value.std_dev``, ``sqrt(sum_i (df/dx_i sigma_i)^2)``,
    but summed with :func:`math.fsum`, whose correctly rounded result does not
    depend on the order of the terms.  uncertainties sums them in the order of
    its derivative dict, and that order is not reproducible: for a matrix
    function (``unumpy.matrix.I``, used by bicycleparameters'
    ``inertia.inertia_components`` for the frames' measured inertias) it
    collects the variables in a ``set`` keyed by ``id()`` (uncertainties 3.2.3
    ``unumpy/core.py``, ``func_with_deriv_to_uncert_func``), i.e. by memory
    address, so ``std_dev`` differs in the last digit from one import to the
    next.
    """
    components = getattr(value, "error_components", None)
    if components is None:
        return 0.0
    return math.sqrt(math.fsum(float(c) ** 2 for c in components().values()))


def nominal_values(pars: Mapping) -> Dict[str, float]:
    return {k: nominal(v) for k, v in pars.items()}


def std_devs(pars: Mapping) -> Dict[str, float]:
    return {k: sigma(v) for k, v in pars.items()}


_LINE = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_]*)\s*=\s*([^#]+?)\s*(#.*)?$")


def read_benchmark_file(path) -> Dict[str, object]:
    """Read a bicycleparameters ``*Benchmark.txt`` file: ``name = value[+/-sigma]`` per line.

    Returns
    -------
    dict
        ``name -> uncertainties.ufloat`` (a ``+/-`` entry) or float.
    """
    from uncertainties import ufloat

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise ParameterError(f"cannot read benchmark parameter file {str(p)!r}: {exc.strerror}") from None
    out: Dict[str, object] = {}
    for i, line in enumerate(text.splitlines(), 1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        m = _LINE.match(line)
        if not m:
            raise ParameterError(f"{p.name}, line {i}: expected 'name = value[+/-sigma]', got {line!r}")
        key, val = m.group(1), m.group(2).replace(" ", "")
        try:
            if "+/-" in val:
                a, b = (float(x) for x in val.split("+/-"))
                # a zero sigma is no uncertainty: a plain float (uncertainties warns about std_dev == 0)
                out[key] = ufloat(a, b) if b != 0.0 else a
            else:
                out[key] = float(val)
        except ValueError:
            raise ParameterError(f"{p.name}, line {i}: {key} is not a number: {val!r}") from None
    return out


def shipped_data_dir() -> Path:
    """bicycleparameters' own data directory (``app-data``) with the shipped bicycles."""
    bp = _require_bicycleparameters()
    return Path(bp.__file__).parent / "app-data"


def shipped_bicycles() -> Tuple[str, ...]:
    """Names of the bicycles whose benchmark parameters ship inside bicycleparameters."""
    d = shipped_data_dir() / "bicycles"
    return tuple(sorted(n for n in os.listdir(d) if (d / n / "Parameters" / f"{n}Benchmark.txt").is_file()))


def benchmark_parameters(name: str) -> Dict[str, object]:
    """Benchmark parameters of a shipped bicycle, with their uncertainties (ufloats)."""
    names = shipped_bicycles()
    if name not in names:
        raise ParameterError(f"unknown bicycleparameters bicycle {name!r}; shipped: {', '.join(names)} "
                             "(a bicycle of your own: bicycleparameters:NAME --bp-data DIR)")
    return read_benchmark_file(shipped_data_dir() / "bicycles" / name / "Parameters" / f"{name}Benchmark.txt")


# ---------------------------------------------------------------------------
# Benchmark parameters -> bike_pin
# ---------------------------------------------------------------------------
def point_from_meijaard(x, y, z) -> Tuple[float, float, float]:
    """A point in Meijaard's frame (x fwd, y right, z down) -> the seed's frame (x fwd, y left, z up)."""
    return tuple(float(c) for c in D @ np.array([x, y, z], dtype=float))  # type: ignore[return-value]


def inertia_from_meijaard(I) -> Tuple[Tuple[float, ...], ...]:
    """An inertia tensor in Meijaard's axes -> the seed's: ``D I D`` (flips ``I_xy``, ``I_xz``)."""
    J = D @ np.asarray(I, dtype=float) @ D
    return tuple(tuple(float(x) for x in row) for row in J)


def _tensor(p: Mapping, body: str) -> np.ndarray:
    g = lambda k: nominal(p.get(f"I{body}{k}", 0.0))  # noqa: E731
    xx, yy, zz, xz, xy, yz = g("xx"), g("yy"), g("zz"), g("xz"), g("xy"), g("yz")
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _check_benchmark_dict(p: Mapping, label: str) -> Dict[str, float]:
    if not isinstance(p, Mapping):
        raise ParameterError(f"{label}: benchmark parameters must be a mapping, got {type(p).__name__}")
    missing = [k for k in BENCHMARK_KEYS if k not in p]
    if missing:
        raise ParameterError(f"{label}: missing benchmark parameter(s) {missing}")
    out = {}
    for k in BENCHMARK_KEYS + OPTIONAL_KEYS:
        if k in p:
            out[k] = number(f"{label}: {k}", nominal(p[k]) if hasattr(p[k], "nominal_value") else p[k])
    for w in ("R", "F"):
        if f"I{w}zz" in out and not math.isclose(out[f"I{w}zz"], out[f"I{w}xx"], rel_tol=1e-9, abs_tol=1e-12):
            raise ParameterError(f"{label}: I{w}zz = {out[f'I{w}zz']} differs from I{w}xx = {out[f'I{w}xx']}: "
                                 "bike_pin's wheels are axisymmetric")
    return out


def from_bicycleparameters(source, name: Optional[str] = None, lean_rider: bool = False) -> BicycleParams:
    """bike_pin parameters of a bicycleparameters bicycle.

    Parameters
    ----------
    source : bicycleparameters.Bicycle or mapping
        A ``Bicycle`` (its ``parameters['Benchmark']``, with the rider if one
        was added) or a dict of benchmark parameters (floats or ufloats, the
        keys of :data:`BENCHMARK_KEYS`, Meijaard's frame).
    name : str, optional
        Label of the result (default: the bicycle's name, else ``"bicycleparameters"``).
    lean_rider : bool
        Split the rider into a lower body on the rear frame and an upper body
        on a lean hinge (:func:`split_yeadon_rider`); needs a ``Bicycle`` whose
        rider was computed by yeadon (``add_rider``).

    Returns
    -------
    BicycleParams
        In the seed's frame; a rigid rider (no lean coordinate) unless ``lean_rider``.

    Raises
    ------
    ParameterError
        Missing or malformed entries, values no bicycle can have (named by
        their bicycleparameters symbol), or no yeadon rider for ``lean_rider``.
    """
    if hasattr(source, "parameters") and hasattr(source, "bicycleName"):
        label = name or str(source.bicycleName)
        rider_name = getattr(source, "riderName", None)
        if rider_name and name is None:
            label = f"{source.bicycleName}+{rider_name}"
        if lean_rider:
            human = getattr(source, "human", None)
            if human is None or "Measured" not in source.parameters:
                raise ParameterError(f"{label}: a leaning rider needs the rider's yeadon segments and the "
                                     "bicycle's measured geometry: add_rider(NAME, reCalc=True) on a bicycle "
                                     "with raw data")
            return _lean_from_bicycle(source, label)
        return _rigid_from_benchmark(source.parameters["Benchmark"], label)
    label = name or "bicycleparameters"
    if lean_rider:
        raise ParameterError(f"{label}: a leaning rider needs yeadon segments (a bicycleparameters Bicycle with "
                             "a rider added) or an explicit split (split_rider)")
    return _rigid_from_benchmark(source, label)


def _rigid_from_benchmark(p: Mapping, label: str, rear_frame: Optional[Body] = None,
                          rider: Optional[Rider] = None) -> BicycleParams:
    q = _check_benchmark_dict(p, label)

    def section(sec, cls, **kw):
        try:
            return build_section(sec, cls, kw)
        except ParameterError as exc:
            raise ParameterError(f"{label}: {exc}") from None

    if rear_frame is None:
        rear_frame = section("rear_frame (B)", Body, mass=q["mB"],
                             com=point_from_meijaard(q["xB"], q.get("yB", 0.0), q["zB"]),
                             inertia=inertia_from_meijaard(_tensor(q, "B")))
    try:
        geometry = Geometry(wheelbase=q["w"], trail=q["c"], head_angle=math.pi / 2 - q["lam"])
    except ParameterError as exc:
        raise ParameterError(f"{label}: {exc} (from w, c, lam = {q['w']}, {q['c']}, {q['lam']})") from None
    kw = dict(
        name=label,
        geometry=geometry,
        rear_wheel=section("rear_wheel (R)", Wheel, radius=q["rR"], mass=q["mR"], inertia_diametral=q["IRxx"],
                           inertia_axial=q["IRyy"]),
        rear_frame=rear_frame,
        front_frame=section("front_frame (H)", Body, mass=q["mH"],
                            com=point_from_meijaard(q["xH"], q.get("yH", 0.0), q["zH"]),
                            inertia=inertia_from_meijaard(_tensor(q, "H"))),
        front_wheel=section("front_wheel (F)", Wheel, radius=q["rF"], mass=q["mF"], inertia_diametral=q["IFxx"],
                            inertia_axial=q["IFyy"]),
        rider=rider,
        gravity=q["g"],
    )
    try:
        return BicycleParams(**kw)
    except ParameterError as exc:
        raise ParameterError(f"{label}: {exc}") from None


# ---------------------------------------------------------------------------
# bike_pin -> benchmark parameters
# ---------------------------------------------------------------------------
def combine_bodies(bodies: Sequence[Tuple[float, np.ndarray, np.ndarray]]):
    """Mass [kg], mass centre (3,) [m] and inertia about it (3, 3) [kg m^2] of rigidly joined bodies.

    ``bodies``: ``(mass, com, inertia about com)`` each, in one frame (parallel-axis theorem).
    """
    m = sum(float(b[0]) for b in bodies)
    c = sum(float(b[0]) * np.asarray(b[1], float) for b in bodies) / m
    I = np.zeros((3, 3))
    for mi, ci, Ii in bodies:
        d = np.asarray(ci, float) - c
        I += np.asarray(Ii, float) + float(mi) * (d @ d * np.eye(3) - np.outer(d, d))
    return m, c, I


def rigid_rider_limit(params: BicycleParams) -> BicycleParams:
    """``params`` with the lean frozen at zero: the rider joined to the rear frame (no lean coordinate)."""
    if params.rider is None:
        return params
    r, b = params.rider, params.rear_frame
    m, c, I = combine_bodies([(b.mass, b.com, b.inertia_matrix), (r.mass, r.com, r.inertia_matrix)])
    body = Body(mass=m, com=tuple(c), inertia=tuple(map(tuple, 0.5 * (I + I.T))))
    return params.replace(rear_frame=body, rider=None)


#: Largest lateral offset / lateral product of inertia the benchmark parameters can drop [m, kg m^2].
_SYMMETRY_ATOL = 1e-12


def to_benchmark_parameters(params: BicycleParams) -> Dict[str, float]:
    """Meijaard's benchmark parameters of ``params`` (for bicycleparameters), rider frozen.

    The inverse of :func:`from_bicycleparameters` for a rigid rider:
    ``from_bicycleparameters(to_benchmark_parameters(p))`` equals ``p``.  A
    leaning rider is joined to the rear frame first (:func:`rigid_rider_limit`).

    Raises
    ------
    ParameterError
        If a mass centre lies off the frame plane or a lateral product of
        inertia is non-zero: Meijaard's parameters describe a laterally
        symmetric bicycle.
    """
    p = rigid_rider_limit(params)
    out: Dict[str, float] = {}
    g = p.geometry
    out.update(w=g.wheelbase, c=g.trail, lam=g.steer_tilt, g=p.gravity)
    for letter, wheel in (("R", p.rear_wheel), ("F", p.front_wheel)):
        out.update({f"r{letter}": wheel.radius, f"m{letter}": wheel.mass, f"I{letter}xx": wheel.inertia_diametral,
                    f"I{letter}yy": wheel.inertia_axial})
    for letter, body, sec in (("B", p.rear_frame, "rear_frame"), ("H", p.front_frame, "front_frame")):
        x, y, z = (D @ np.array(body.com)).tolist()
        I = D @ body.inertia_matrix @ D
        if abs(y) > _SYMMETRY_ATOL or abs(I[0, 1]) > _SYMMETRY_ATOL or abs(I[1, 2]) > _SYMMETRY_ATOL:
            raise ParameterError(f"{sec} is not laterally symmetric (com y = {y:g} m, I_xy = {I[0, 1]:g}, "
                                 f"I_yz = {I[1, 2]:g} kg m^2): Meijaard's benchmark parameters cannot express it")
        out.update({f"x{letter}": x, f"z{letter}": z, f"m{letter}": body.mass, f"I{letter}xx": I[0, 0],
                    f"I{letter}yy": I[1, 1], f"I{letter}zz": I[2, 2], f"I{letter}xz": I[0, 2]})
    return {k: float(out[k]) for k in BENCHMARK_KEYS}


# ---------------------------------------------------------------------------
# A leaning rider
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class RiderSplit:
    """A rider split at the hips, in the **seed's** frame (z up).

    Attributes
    ----------
    lower, upper : tuple (mass [kg], com shape (3,) [m], inertia shape (3, 3) [kg m^2])
        Lower body (joins the rear frame) and upper body (leans), each about its own mass centre.
    hinge : ndarray, shape (3,)
        A point of the lean axis [m] (the axis is the rear frame's x axis).
    method : str
        ``"yeadon segments"`` or ``"HAT fraction"``.
    """

    lower: tuple
    upper: tuple
    hinge: np.ndarray
    method: str


def split_yeadon_rider(human, measured: Mapping, benchmark: Mapping) -> RiderSplit:
    """Split a yeadon human seated on a bicycle at the hips (see the module docstring).

    Parameters
    ----------
    human : yeadon.Human
        Configured on the bicycle (``Bicycle.human`` after ``add_rider``).
    measured, benchmark : mapping
        The bicycle's measured and (bicycle-only or combined) benchmark
        parameters, to place yeadon's origin (bicycleparameters'
        ``yeadon_vec_to_bicycle_vec``).

    Returns
    -------
    RiderSplit
    """
    from bicycleparameters.rider import yeadon_vec_to_bicycle_vec

    # yeadon frame -> Meijaard frame (bicycleparameters.rider: the same matrix)
    R = np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])

    def to_seed(vec_yeadon) -> np.ndarray:
        v = yeadon_vec_to_bicycle_vec(np.asarray(vec_yeadon, float).reshape(3, 1), measured, benchmark)
        return D @ np.asarray(v, float).ravel()

    parts = []
    for segs in (LOWER_SEGMENTS, UPPER_SEGMENTS):
        m, c, I = human.combine_inertia(segs)
        I_seed = D @ (R @ np.asarray(I, float) @ R.T) @ D
        parts.append((float(m), to_seed(c), 0.5 * (I_seed + I_seed.T)))
    hips = 0.5 * (np.asarray(human.J1.pos, float).ravel() + np.asarray(human.K1.pos, float).ravel())
    return RiderSplit(lower=parts[0], upper=parts[1], hinge=to_seed(hips), method="yeadon segments")


def split_rider(mass: float, com, inertia, hinge, upper_fraction: float = HAT_FRACTION) -> RiderSplit:
    """Rough split of a rigid rider (seed frame) when no yeadon segments exist.

    Stated approximation: the upper body carries ``upper_fraction`` of the
    mass (Winter's head-arms-trunk, 0.678); the lower body's mass centre is
    at the hinge (legs and pelvis around the saddle), the upper body's
    follows from the rider's mass centre; the lower body takes the share
    ``1 - upper_fraction`` of the rider's central inertia and the upper body
    the rest minus the parallel-axis terms, so the split conserves mass,
    mass centre and inertia exactly.

    Raises
    ------
    ParameterError
        If the upper body's inertia comes out indefinite (hinge too far
        from the rider's mass centre for this rule).
    """
    m = number("rider mass", mass)
    f = number("upper_fraction", upper_fraction)
    if not 0.0 < f < 1.0:
        raise ParameterError(f"upper_fraction must be in (0, 1), got {f!r}")
    c = np.asarray(com, float)
    h = np.asarray(hinge, float)
    I = np.asarray(inertia, float)
    m_u, m_l = f * m, (1.0 - f) * m
    c_l = h.copy()
    c_u = (m * c - m_l * c_l) / m_u
    I_l = (1.0 - f) * I

    def steiner(mi, d):
        return mi * (d @ d * np.eye(3) - np.outer(d, d))

    I_u = I - I_l - steiner(m_u, c_u - c) - steiner(m_l, c_l - c)
    ev = np.linalg.eigvalsh(I_u)
    if ev[0] < -1e-9 * max(np.max(np.abs(I)), 1e-300):
        raise ParameterError(f"split_rider: the upper body's inertia is indefinite (eigenvalues {ev.tolist()}); "
                             "the hinge is too far from the rider's mass centre for the HAT rule: use yeadon")
    return RiderSplit(lower=(m_l, c_l, I_l), upper=(m_u, c_u, I_u), hinge=h, method="HAT fraction")


def with_leaning_rider(bicycle_only: BicycleParams, split: RiderSplit, name: Optional[str] = None) -> BicycleParams:
    """A bicycle (no rider) plus a split rider: lower body joined to the rear frame, upper body leaning."""
    if bicycle_only.rider is not None:
        raise ParameterError("with_leaning_rider needs a bicycle without a leaning rider")
    b = bicycle_only.rear_frame
    m, c, I = combine_bodies([(b.mass, b.com, b.inertia_matrix), split.lower])
    rear = build_section("rear_frame (B + lower body)", Body,
                         dict(mass=m, com=tuple(c), inertia=tuple(map(tuple, 0.5 * (I + I.T)))))
    mu, cu, Iu = split.upper
    rider = build_section("rider (upper body)", Rider,
                          dict(mass=mu, com=tuple(cu), inertia=tuple(map(tuple, Iu)), hinge=tuple(split.hinge)))
    return bicycle_only.replace(name=name or bicycle_only.name, rear_frame=rear, rider=rider)


def _lean_from_bicycle(bicycle, label: str) -> BicycleParams:
    rider_par = bicycle.riderPar.get("Benchmark")
    combined = bicycle.parameters["Benchmark"]
    # The bicycle alone: the combined rear frame minus the rider (inverse of combine_bike_rider).
    bike_only = bicycle_only_benchmark(combined, rider_par)
    split = split_yeadon_rider(bicycle.human, bicycle.parameters["Measured"], bike_only)
    base = _rigid_from_benchmark(bike_only, label)
    return with_leaning_rider(base, split, name=label + " (leaning)")


def bicycle_only_benchmark(combined: Mapping, rider_par: Mapping) -> Dict[str, float]:
    """Benchmark parameters without the rider: ``B = (B + rider) - rider`` (parallel-axis theorem)."""
    c = nominal_values(combined)
    r = nominal_values(rider_par)
    mB = c["mB"] - r["mB"]
    pB = np.array([c["xB"], c.get("yB", 0.0), c["zB"]])
    pr = np.array([r["xB"], r.get("yB", 0.0), r["zB"]])
    p_bike = (c["mB"] * pB - r["mB"] * pr) / mB

    def tensor(d):
        return np.array([[d["IBxx"], d.get("IBxy", 0.0), d["IBxz"]], [d.get("IBxy", 0.0), d["IByy"], d.get("IByz", 0.0)],
                         [d["IBxz"], d.get("IByz", 0.0), d["IBzz"]]])

    def steiner(mi, dv):
        return mi * (dv @ dv * np.eye(3) - np.outer(dv, dv))

    I = tensor(c) - (tensor(r) + steiner(r["mB"], pr - pB)) - steiner(mB, p_bike - pB)
    out = dict(c)
    out.update(mB=mB, xB=p_bike[0], yB=p_bike[1], zB=p_bike[2], IBxx=I[0, 0], IByy=I[1, 1], IBzz=I[2, 2],
               IBxz=I[0, 2], IBxy=I[0, 1], IByz=I[1, 2])
    return out


# ---------------------------------------------------------------------------
# Named bicycles: bicycleparameters:NAME[+RIDER]
# ---------------------------------------------------------------------------
@dataclass(frozen=True)
class ImportedBicycle:
    """A bicycleparameters bicycle converted, with the source values kept.

    Attributes
    ----------
    params : BicycleParams
        Nominal values, seed frame.
    benchmark : dict
        The benchmark parameters as bicycleparameters gives them (Meijaard's
        frame, ``uncertainties.ufloat`` where the source has ``+/-sigma``),
        rider included when one was added.
    sigmas : dict
        Standard deviation of each benchmark entry (0 where none is given).
    source : str
        Where they came from.
    """

    params: BicycleParams
    benchmark: Dict[str, object] = field(repr=False)
    sigmas: Dict[str, float] = field(repr=False)
    source: str = ""


def import_bicycle(name: str, rider: Optional[str] = None, path_to_data=None,
                   lean_rider: bool = False) -> ImportedBicycle:
    """Import a bicycle: shipped benchmark parameters, or a data directory through bicycleparameters.

    Parameters
    ----------
    name : str
        Bicycle name (a shipped one, :func:`shipped_bicycles`, or a folder of
        ``path_to_data/bicycles``).
    rider : str, optional
        Rider name (a folder of ``path_to_data/riders``), added as
        ``Bicycle(name, pathToData=path_to_data).add_rider(rider)`` does.
    path_to_data : path, optional
        A bicycleparameters data directory; required with ``rider``.
    lean_rider : bool
        Split the rider at the hips (:func:`split_yeadon_rider`).
    """
    if not isinstance(name, str) or not name:
        raise ParameterError(f"bicycle name must be a non-empty string, got {name!r}")
    if path_to_data is None:
        if rider is not None:
            raise ParameterError(f"bicycleparameters:{name}+{rider}: a rider needs its data directory "
                                 "(--bp-data DIR, with DIR/riders/{rider}/RawData)")
        if lean_rider:
            raise ParameterError(f"bicycleparameters:{name}: the shipped benchmark parameters hold no rider "
                                 "to lean; use NAME+RIDER with --bp-data DIR")
        pars = benchmark_parameters(name)
        return ImportedBicycle(from_bicycleparameters(pars, name=name), pars, std_devs(pars),
                               source=f"bicycleparameters {name} (shipped benchmark parameters)")
    bp = _require_bicycleparameters()
    d = Path(path_to_data)
    if not (d / "bicycles" / name).is_dir():
        have = sorted(p.name for p in (d / "bicycles").iterdir()) if (d / "bicycles").is_dir() else []
        raise ParameterError(f"no bicycle {name!r} in {str(d)!r} (expected {str(d / 'bicycles' / name)!r}); "
                             f"found: {', '.join(have) or 'none'}")
    if rider is not None and not (d / "riders" / rider).is_dir():
        have = sorted(p.name for p in (d / "riders").iterdir()) if (d / "riders").is_dir() else []
        raise ParameterError(f"no rider {rider!r} in {str(d)!r}; found: {', '.join(have) or 'none'}")
    if lean_rider and rider is None:
        raise ParameterError(f"bicycleparameters:{name}: --lean-rider needs a rider (NAME+RIDER)")
    raw = (d / "bicycles" / name / "RawData").is_dir()
    try:
        with _quiet(), _fresh_yeadon_densities() as pin_densities:
            bike = bp.Bicycle(name, pathToData=str(d), forceRawCalc=raw)
            if rider is not None:
                bike.add_rider(rider, reCalc=raw)
                pin_densities(bike.human)
    except ParameterError:
        raise
    except Exception as exc:  # bicycleparameters raises bare exceptions on bad data
        raise ParameterError(f"bicycleparameters could not load {name}{'+' + rider if rider else ''} from "
                             f"{str(d)!r}: {type(exc).__name__}: {exc}") from None
    label = name if rider is None else f"{name}+{rider}"
    params = from_bicycleparameters(bike, name=label, lean_rider=lean_rider)
    pars = dict(bike.parameters["Benchmark"])
    return ImportedBicycle(params, pars, std_devs(pars), source=f"bicycleparameters data {str(d)!r}")


def parse_spec(spec: str) -> Tuple[str, Optional[str]]:
    """``bicycleparameters:NAME[+RIDER]`` -> ``(NAME, RIDER or None)``."""
    body = spec[len(SPEC_PREFIX):] if spec.startswith(SPEC_PREFIX) else spec
    name, _, rider = body.partition("+")
    if not name or (_ and not rider):
        raise ParameterError(f"expected bicycleparameters:NAME or bicycleparameters:NAME+RIDER, got {spec!r}")
    return name, (rider or None)


def resolve_spec(spec: str, path_to_data=None, lean_rider: bool = False) -> BicycleParams:
    """Parameters of ``bicycleparameters:NAME[+RIDER]`` (see :func:`import_bicycle`)."""
    name, rider = parse_spec(spec)
    return import_bicycle(name, rider, path_to_data, lean_rider).params
