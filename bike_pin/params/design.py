"""Design parameters: single numbers of a parameter set, by name, for design sweeps.

A design sweep varies one number of the bicycle or the rider at a time
(``bike-pin sweep cruise --grid trail=0.04:0.12:0.01``); this module is the
naming scheme and the mapping of each name onto the parameter table
(:data:`bike_pin.params.core.SECTIONS`, the TOML layout of ``examples/params.toml``).

The names
---------
* ``SECTION.FIELD`` for every scalar of a table: ``geometry.wheelbase``,
  ``geometry.trail``, ``geometry.head_angle``; ``rear_wheel.radius``, ``.mass``,
  ``.inertia_diametral``, ``.inertia_axial`` (and ``front_wheel.*``);
  ``rear_frame.mass``, ``front_frame.mass``, ``rider.mass``; ``gravity``.
* ``SECTION.VECTOR.C`` for a component of a point: ``rear_frame.com.x``,
  ``rider.com.z``, ``rider.hinge.z`` (``x`` forward, ``y`` left, ``z`` up, upright,
  the seed's frame).
* ``SECTION.inertia.IJ`` for an inertia entry about the body's mass centre
  (``xx yy zz xy xz yz``; a product sets both symmetric entries).
* Short names: ``wheelbase``, ``trail``, ``head_angle`` (the ``geometry`` fields).
* Derived quantities, each mapped onto one base number:

  - ``steer_tilt`` [rad], Meijaard's lambda: ``head_angle = pi/2 - steer_tilt``;
  - ``rider.lean_inertia`` [kg m^2]: the upper body's moment of inertia about the
    lean hinge axis (the rear frame's x axis through ``rider.hinge``),
    ``I_xx + m ((y_c - y_h)^2 + (z_c - z_h)^2)``; it sets ``rider.inertia.xx``;
  - ``wheels.inertia_scale`` [-]: a factor on both wheels' inertias, axial and
    diametral (the wheels keep their shape), relative to the parameter set's own
    (1 is the set itself).

What is held fixed
------------------
Everything else in the table.  Positions are of the upright bicycle in the ground
frame, so changing the trail or the head angle moves the steer axis (it meets the
ground at ``wheelbase + trail``, tilted by the head angle) while the wheelbase,
both wheel centres and the front frame's mass centre and inertia stay where they
are (Meijaard et al. 2007's parametrization, in which trail and head angle are
themselves base parameters).  A mass changes alone: the body's mass centre and
inertia tensor stay as given.  A wheel's radius moves its centre (it sits at its
radius above the ground), nothing else.

Every changed set is validated as a whole by :class:`~bike_pin.params.BicycleParams`
(an inertia that is no longer positive semi-definite, a mass centre below the
ground: one-line :class:`~bike_pin.params.ParameterError`).  On the compiled
backend a design change changes only the parameter vector ``p`` of the generated
functions (:mod:`bike_pin.compiled.spec`), so it builds nothing -- except that a
number that is exactly 0 in the base set (the seed rider's ``inertia.yy``, every
lateral coordinate) is a constant of its build: giving it another value is a new
structure and builds once.
"""
from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from ..util.ranges import Range
from .core import BicycleParams
from .validation import LIMITS, ParameterError

#: Axes of a point's components and of an inertia tensor's entries.
AXES = {"x": 0, "y": 1, "z": 2}
INERTIA_ENTRIES = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}
#: Short names of the geometry fields.
ALIASES = {"wheelbase": "geometry.wheelbase", "trail": "geometry.trail", "head_angle": "geometry.head_angle"}

Table = dict


class UnknownDesignParameterError(ParameterError):
    """A name that is not a design parameter (the message lists the valid names)."""


@dataclass(frozen=True)
class DesignParameter:
    """One design parameter: its name, unit, valid range, and how it reads and writes the table.

    Attributes
    ----------
    name : str
    help : str
        One line: what it is and what it changes.
    unit : str
    range : Range
        A first check of a value (the changed set is validated as a whole after).
    get : callable ``(table) -> float``
        Its value in a parameter table (``BicycleParams.to_dict()``).
    set : callable ``(table, value) -> None``
        Writes the value into the table (in place).
    rider : bool
        It needs a leaning rider (a ``[rider]`` table).
    writes : tuple of str
        The base numbers it writes (``SECTION.FIELD[.C]`` names); two parameters of one design may not
        write the same number (``trail`` and ``geometry.trail``).
    """

    name: str
    help: str
    unit: str
    range: Range
    get: Callable[[Table], float]
    set: Callable[[Table, float], None]
    rider: bool = False
    writes: tuple[str, ...] = ()

    def check(self, value) -> float:
        """``value`` as a float in :attr:`range`, else a one-line :class:`~bike_pin.params.ParameterError`."""
        if isinstance(value, bool) or not isinstance(value, (int, float)) and type(value).__module__ != "numpy":
            raise ParameterError(f"design parameter {self.name} must be a number, got {value!r}")
        v = float(value)
        if not self.range.contains(v):
            raise ParameterError(f"design parameter {self.name} must be {self.range.requirement(value)}, got {value!r}")
        return v


def _field(section: str, key: str):
    def get(t):
        return float(t[section][key])

    def put(t, v):
        t[section][key] = float(v)
    return get, put


def _component(section: str, key: str, i: int):
    def get(t):
        return float(t[section][key][i])

    def put(t, v):
        vec = list(t[section][key])
        vec[i] = float(v)
        t[section][key] = vec
    return get, put


def _entry(section: str, i: int, j: int):
    def get(t):
        return float(t[section]["inertia"][i][j])

    def put(t, v):
        m = [list(r) for r in t[section]["inertia"]]
        m[i][j] = m[j][i] = float(v)
        t[section]["inertia"] = m
    return get, put


def _lean_arm2(t) -> float:
    r = t["rider"]
    return (r["com"][1] - r["hinge"][1]) ** 2 + (r["com"][2] - r["hinge"][2]) ** 2


def _lean_get(t):
    return float(t["rider"]["inertia"][0][0] + t["rider"]["mass"] * _lean_arm2(t))


def _lean_set(t, v):
    _entry("rider", 0, 0)[1](t, float(v) - t["rider"]["mass"] * _lean_arm2(t))


def _scale_get(t):
    return 1.0


def _scale_set(t, k):
    for w in ("rear_wheel", "front_wheel"):
        for f in ("inertia_diametral", "inertia_axial"):
            t[w][f] = float(t[w][f]) * float(k)


def _tilt_get(t):
    return math.pi / 2 - float(t["geometry"]["head_angle"])


def _tilt_set(t, v):
    t["geometry"]["head_angle"] = math.pi / 2 - float(v)


def _catalogue() -> dict[str, DesignParameter]:
    L, lat = LIMITS["length"], LIMITS["lateral"]
    length = Range(0.0, L, low_open=True)
    signed = Range(-L, L)
    mass = Range(LIMITS["mass_min"], LIMITS["mass_max"])
    moment = Range(0.0, 1e4)
    product = Range(-1e4, 1e4)
    out: dict[str, DesignParameter] = {}

    def add(name, help, unit, rng, getset, rider=False, writes=None):
        out[name] = DesignParameter(name, help, unit, rng, *getset, rider=rider,
                                    writes=tuple(writes) if writes else (name,))

    add("geometry.wheelbase", "wheelbase w (the steer axis moves with the front wheel)", "m", length,
        _field("geometry", "wheelbase"))
    add("geometry.trail", "trail t: the steer axis meets the ground at w + t", "m", signed,
        _field("geometry", "trail"))
    add("geometry.head_angle", "head angle alpha of the steer axis above the horizontal", "rad",
        Range(0.0, math.pi / 2, low_open=True, high_open=True), _field("geometry", "head_angle"))
    for w in ("rear_wheel", "front_wheel"):
        add(f"{w}.radius", f"{w.replace('_', ' ')} radius (its centre moves with it)", "m", length,
            _field(w, "radius"))
        add(f"{w}.mass", f"{w.replace('_', ' ')} mass (inertia unchanged)", "kg", mass, _field(w, "mass"))
        add(f"{w}.inertia_diametral", f"{w.replace('_', ' ')} diametral inertia I_xx = I_zz", "kg m^2", moment,
            _field(w, "inertia_diametral"))
        add(f"{w}.inertia_axial", f"{w.replace('_', ' ')} spin inertia I_yy about its axle", "kg m^2", moment,
            _field(w, "inertia_axial"))
    for body in ("rear_frame", "front_frame", "rider"):
        r = body == "rider"
        what = "the rider's upper body" if r else body.replace("_", " ")
        add(f"{body}.mass", f"mass of {what} (mass centre and inertia unchanged)", "kg", mass,
            _field(body, "mass"), r)
        for c, i in AXES.items():
            add(f"{body}.com.{c}", f"{c} of the mass centre of {what}, upright", "m",
                Range(-lat, lat) if c == "y" else signed, _component(body, "com", i), r)
        for e, (i, j) in INERTIA_ENTRIES.items():
            add(f"{body}.inertia.{e}", f"inertia I_{e} of {what} about its mass centre", "kg m^2",
                moment if i == j else product, _entry(body, i, j), r)
    for c, i in AXES.items():
        add(f"rider.hinge.{c}", f"{c} of a point of the lean hinge axis, upright", "m",
            Range(-lat, lat) if c == "y" else signed, _component("rider", "hinge", i), True)
    add("gravity", "gravitational acceleration g", "m/s^2", Range(0.0, LIMITS["gravity_max"], low_open=True),
        (lambda t: float(t["gravity"]), lambda t, v: t.__setitem__("gravity", float(v))))
    for short, full in ALIASES.items():
        d = out[full]
        out[short] = DesignParameter(short, d.help + f" (= {full})", d.unit, d.range, d.get, d.set,
                                     writes=(full,))
    add("steer_tilt", "Meijaard's steer-axis tilt lambda; sets head_angle = pi/2 - lambda", "rad",
        Range(0.0, math.pi / 2, low_open=True, high_open=True), (_tilt_get, _tilt_set),
        writes=["geometry.head_angle"])
    add("rider.lean_inertia", "the upper body's inertia about the lean hinge axis, I_xx + m d^2; sets "
        "rider.inertia.xx (mass, mass centre and hinge fixed)", "kg m^2", moment, (_lean_get, _lean_set), True,
        writes=["rider.inertia.xx"])
    add("wheels.inertia_scale", "factor on both wheels' axial and diametral inertias (1: the set's own; "
        "masses and radii fixed)", "-", Range(0.0, 100.0, low_open=True), (_scale_get, _scale_set),
        writes=[f"{w}.{f}" for w in ("rear_wheel", "front_wheel") for f in ("inertia_diametral", "inertia_axial")])
    return out


#: Every design parameter, by name.
DESIGN_PARAMETERS: dict[str, DesignParameter] = _catalogue()


def design_names_text() -> str:
    """The valid names in one line, grouped (``rear_frame.inertia.{xx,yy,...}``)."""
    groups: dict[str, list[str]] = {}
    for n in DESIGN_PARAMETERS:
        head, _, tail = n.rpartition(".")
        groups.setdefault(head, []).append(tail)
    parts = []
    for head, tails in groups.items():
        if not head:
            parts.extend(tails)
        else:
            parts.append(f"{head}.{tails[0]}" if len(tails) == 1 else f"{head}.{{{','.join(tails)}}}")
    return ", ".join(parts)


def is_design_parameter(name: str) -> bool:
    """Whether ``name`` is a design parameter."""
    return name in DESIGN_PARAMETERS


def design_parameter(name: str) -> DesignParameter:
    """The design parameter ``name``; :class:`UnknownDesignParameterError` (listing the valid names) if none."""
    try:
        return DESIGN_PARAMETERS[name]
    except KeyError:
        raise UnknownDesignParameterError(f"unknown design parameter {name!r}; valid: {design_names_text()}") \
            from None


def _table(params) -> Table:
    return copy.deepcopy(params.to_dict() if isinstance(params, BicycleParams) else dict(params))


def design_value(params, name: str) -> float:
    """The value of design parameter ``name`` in ``params`` (a parameter set or its table)."""
    d = design_parameter(name)
    t = _table(params)
    _needs_rider(d, t)
    return d.get(t)


def _needs_rider(d: DesignParameter, t: Table) -> None:
    if d.rider and "rider" not in t:
        raise ParameterError(f"design parameter {d.name!r} needs a leaning rider; parameter set "
                             f"{t.get('name', '?')!r} has none (a rigid rider)")


def apply_design(params, changes: Mapping[str, float]) -> BicycleParams:
    """``params`` with the design parameters ``changes`` (name -> value) set, validated as a whole.

    The changes are applied in their order; the name of the set is kept; a value equal to the set's
    own changes nothing (so a derived parameter at its own value is the set, bit for bit).  An unknown name, a value
    out of its range or a changed set that is not a valid bicycle raise a one-line
    :class:`~bike_pin.params.ParameterError` naming the parameter.
    """
    from .tables import params_from_dict

    t = _table(params)
    written: dict[str, str] = {}
    for name in changes:
        for w in design_parameter(name).writes:
            if w in written:
                raise ParameterError(f"design parameters {written[w]!r} and {name!r} both set {w}; give one")
            written[w] = name
    for name, value in changes.items():
        d = design_parameter(name)
        _needs_rider(d, t)
        v = d.check(value)
        if d.get(t) != v:  # a derived value set to its own is the set itself, not its round-off
            d.set(t, v)
    try:
        return params_from_dict(t, name=t.get("name", "custom"))
    except ParameterError as exc:
        shown = ", ".join(f"{k} = {v!r}" for k, v in changes.items())
        raise ParameterError(f"design {shown}: {exc}") from None


__all__ = ["ALIASES", "DESIGN_PARAMETERS", "DesignParameter", "Range", "UnknownDesignParameterError",
           "apply_design", "design_names_text", "design_parameter", "design_value", "is_design_parameter"]
