"""Physical parameters of the bicycle with rider.

All parameters are expressed in the seed's frame XYZ (Fig. 1 of "Biking Without
Pedaling"): origin at the rear-wheel contact point of the upright bicycle, ``x``
forward, ``y`` to the left, ``z`` up.  Positions are of the upright equilibrium
configuration (all angles zero).  Inertia tensors are about the body's own
mass centre, in the same axes.

Meijaard et al. (2007) use ``x`` forward, ``y`` right, ``z`` down.  The
conversion of a point is ``(x, y, z) -> (x, -y, -z)`` and of an inertia tensor
``I -> D I D`` with ``D = diag(1, -1, -1)``, which flips the sign of the
products ``I_xy`` and ``I_xz``.  :func:`meijaard2007` does exactly this.

Every dataclass is frozen and validated on construction.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, asdict
from pathlib import Path
from typing import Callable, Mapping, Optional, Tuple

import numpy as np

from . import validation as _v
from .validation import InertiaWarning, ParameterError, ParameterWarning

Vector3 = Tuple[float, float, float]
Matrix3 = Tuple[Vector3, Vector3, Vector3]

class UnknownPresetError(KeyError):
    """The requested preset name is not in :data:`PRESETS`."""

    def __str__(self) -> str:  # KeyError quotes its message; keep it readable
        return str(self.args[0])


@dataclass(frozen=True)
class Geometry:
    """Frame geometry.

    Attributes
    ----------
    wheelbase : float
        ``w`` [m]: distance between the two wheel contact points, upright.
    trail : float
        ``t`` (seed) or ``c`` (Meijaard) [m]: distance from the front contact
        point forward to the point where the steer axis meets the ground.
    head_angle : float
        ``alpha`` [rad]: angle of the steer axis above the horizontal, in
        ``(0, pi/2)``.  Meijaard's steer-axis tilt is ``lambda = pi/2 - alpha``.
    """

    wheelbase: float
    trail: float
    head_angle: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "wheelbase", _v.length("geometry.wheelbase", self.wheelbase, True))
        object.__setattr__(self, "trail", _v.length("geometry.trail", self.trail))
        a = _v.number("geometry.head_angle", self.head_angle)
        if not 0.0 < a < math.pi / 2:
            raise ParameterError(f"geometry.head_angle must be in (0, pi/2) rad, got {a!r}")
        object.__setattr__(self, "head_angle", a)

    @property
    def steer_tilt(self) -> float:
        """Meijaard's steer-axis tilt ``lambda = pi/2 - alpha`` [rad]."""
        return math.pi / 2 - self.head_angle

    @property
    def steer_axis(self) -> np.ndarray:
        """Unit vector of the steer axis, shape (3,): ``(cos a, 0, -sin a)``.

        It points down and forward (the seed's twist xi_7), so a positive steer
        angle turns the front wheel to the right (clockwise seen from above).
        """
        a = self.head_angle
        return np.array([math.cos(a), 0.0, -math.sin(a)])

    @property
    def steer_axis_ground_point(self) -> np.ndarray:
        """Point where the steer axis meets the ground, shape (3,): ``(w + t, 0, 0)`` [m]."""
        return np.array([self.wheelbase + self.trail, 0.0, 0.0])


@dataclass(frozen=True)
class Wheel:
    """A wheel: a thin axisymmetric disc rolling on a knife edge.

    Attributes
    ----------
    radius : float
        ``R_rw`` / ``R_fw`` (seed), ``r_R`` / ``r_F`` (Meijaard) [m].
    mass : float
        ``m_rw`` / ``m_fw`` [kg].
    inertia_diametral : float
        ``I_xx = I_zz`` of the wheel about its centre [kg m^2].
    inertia_axial : float
        ``I_yy`` of the wheel about its axle [kg m^2].
    """

    radius: float
    mass: float
    inertia_diametral: float
    inertia_axial: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "radius", _v.length("wheel.radius", self.radius, True))
        object.__setattr__(self, "mass", _v.mass("wheel.mass", self.mass))
        for f in ("inertia_diametral", "inertia_axial"):
            object.__setattr__(self, f, _v.number(f"wheel.{f}", getattr(self, f)))
        _v.inertia("wheel.inertia", self.inertia_matrix)
        _v.gyration("wheel.inertia", self.mass, self.inertia_matrix)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia tensor about the centre, shape (3, 3) [kg m^2], axle along ``y``."""
        d, a = float(self.inertia_diametral), float(self.inertia_axial)
        return np.diag([d, a, d])


@dataclass(frozen=True)
class Body:
    """A rigid frame body (rear frame, front frame).

    Attributes
    ----------
    mass : float
        ``m_rf`` / ``m_ff`` [kg].
    com : tuple of 3 float
        ``(x, y, z)`` of the mass centre in the upright configuration [m]
        (Table 1: ``x_rf, y_rf, z_rf``).
    inertia : 3x3 tuple
        Inertia tensor about the mass centre in the seed's axes [kg m^2]
        (Table 3: ``I_rf``, ``I_ff``).
    """

    mass: float
    com: Vector3
    inertia: Matrix3

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _v.mass("body.mass", self.mass))
        object.__setattr__(self, "com", _v.point("body.com", self.com))
        object.__setattr__(self, "inertia", _v.inertia("body.inertia", self.inertia))
        _v.gyration("body.inertia", self.mass, self.inertia)

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia tensor about the mass centre, shape (3, 3) [kg m^2]."""
        return np.array(self.inertia, dtype=float)


@dataclass(frozen=True)
class Rider:
    """The rider's upper body, leaning about a hinge on the rear frame.

    The hinge axis is the rear frame's ``-x`` axis (the seed's twist xi_13),
    so a positive lean ``rho`` tilts the rider to the left, the same way as a
    positive roll ``phi_r``.

    Attributes
    ----------
    mass : float
        ``m_ri`` [kg].
    com : tuple of 3 float
        ``(x_ri, y_ri, z_ri)``, mass centre, upright [m].
    inertia : 3x3 tuple
        ``I_ri`` about the mass centre [kg m^2].
    hinge : tuple of 3 float
        ``(x_le, y_le, z_le)``, a point of the lean hinge axis [m].
    """

    mass: float
    com: Vector3
    inertia: Matrix3
    hinge: Vector3

    def __post_init__(self) -> None:
        object.__setattr__(self, "mass", _v.mass("rider.mass", self.mass))
        object.__setattr__(self, "com", _v.point("rider.com", self.com))
        object.__setattr__(self, "inertia", _v.inertia("rider.inertia", self.inertia))
        _v.gyration("rider.inertia", self.mass, self.inertia)
        object.__setattr__(self, "hinge", _v.point("rider.hinge", self.hinge, what="the lean hinge"))

    @property
    def inertia_matrix(self) -> np.ndarray:
        """Inertia tensor about the mass centre, shape (3, 3) [kg m^2]."""
        return np.array(self.inertia, dtype=float)


@dataclass(frozen=True)
class BicycleParams:
    """All parameters of a bicycle with (optionally leaning) rider.

    Attributes
    ----------
    name : str
        Label used in outputs.
    geometry : Geometry
    rear_wheel, front_wheel : Wheel
    rear_frame, front_frame : Body
        With ``rider=None`` the rider is part of ``rear_frame`` (Meijaard's B).
    rider : Rider or None
        The leaning rider; ``None`` for a rigid rider (3 independent speeds).
    gravity : float
        ``g`` [m/s^2], acting along ``-z``.
    """

    name: str
    geometry: Geometry
    rear_wheel: Wheel
    rear_frame: Body
    front_frame: Body
    front_wheel: Wheel
    rider: Optional[Rider] = None
    gravity: float = 9.81

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise ParameterError(f"name must be a string, got {type(self.name).__name__} ({self.name!r})")
        object.__setattr__(self, "gravity", _v.check_gravity(self.gravity))
        for fname, typ in (("geometry", Geometry), ("rear_wheel", Wheel), ("front_wheel", Wheel),
                           ("rear_frame", Body), ("front_frame", Body)):
            if not isinstance(getattr(self, fname), typ):
                raise ParameterError(f"{fname} must be a {typ.__name__}, got {type(getattr(self, fname)).__name__}")
        if self.rider is not None and not isinstance(self.rider, Rider):
            raise ParameterError(f"rider must be a Rider or None, got {type(self.rider).__name__}")
        for msg in _v.plausibility(self):
            _v.warn(msg)

    # -- fingerprints --------------------------------------------------------
    @property
    def has_rider(self) -> bool:
        """True if the rider leans on a hinge (4 independent speeds)."""
        return self.rider is not None

    @property
    def total_mass(self) -> float:
        """Mass of bicycle and rider [kg]."""
        m = self.rear_wheel.mass + self.rear_frame.mass + self.front_frame.mass + self.front_wheel.mass
        return m + (self.rider.mass if self.rider is not None else 0.0)

    @property
    def total_com(self) -> np.ndarray:
        """Mass centre of bicycle and rider, upright, shape (3,) [m]."""
        g = self.geometry
        items = [
            (self.rear_wheel.mass, np.array([0.0, 0.0, self.rear_wheel.radius])),
            (self.rear_frame.mass, np.array(self.rear_frame.com)),
            (self.front_frame.mass, np.array(self.front_frame.com)),
            (self.front_wheel.mass, np.array([g.wheelbase, 0.0, self.front_wheel.radius])),
        ]
        if self.rider is not None:
            items.append((self.rider.mass, np.array(self.rider.com)))
        return sum(m * p for m, p in items) / sum(m for m, _ in items)

    def to_dict(self) -> dict:
        """Nested plain-python dict in the TOML schema of :func:`load_params`."""
        d = asdict(self)
        if d["rider"] is None:
            del d["rider"]
        return d

    def replace(self, **changes) -> "BicycleParams":
        """A copy with top-level fields replaced (validated again)."""
        import dataclasses

        return dataclasses.replace(self, **changes)


# ---------------------------------------------------------------------------
# Presets
# ---------------------------------------------------------------------------

#: Front-frame product of inertia, tensor entry ``I_ff[0, 2]`` in the seed
#: frame (z up) [kg m^2].  Table 3 prints ``-0.0162``, but only ``+0.0162``
#: reproduces the seed's own Eq. 10 entries that depend on it (M_L[2, 2] =
#: 0.2863 and C1[2, 2] = 1.4703 to the printed digits; -0.0162 gives 0.3073
#: and 1.4798).  The printed sign is the z-down convention of Meijaard et al.
#: (their front frame H also has a negative I_xz), so the preset uses +0.0162;
#: ``seed(front_frame_ixz=-0.0162)`` gives the table's literal sign.  See
#: docs/reproduction.md, "front-frame product of inertia".
SEED_FRONT_FRAME_IXZ = +0.0162
#: The value printed in Table 3.
SEED_FRONT_FRAME_IXZ_PRINTED = -0.0162


def seed(front_frame_ixz: float = SEED_FRONT_FRAME_IXZ) -> BicycleParams:
    """Tables 1 and 3 of the seed ("Biking Without Pedaling").

    Table 3 prints ``I_rf`` twice; the second one is the front frame's
    ``I_ff``.  ``front_frame_ixz`` is its tensor entry ``I_xz`` in the
    z-up seed frame; the default :data:`SEED_FRONT_FRAME_IXZ` = +0.0162 is
    the sign the seed's Eq. 10 implies (Table 3 prints -0.0162).
    """
    geometry = Geometry(wheelbase=1.02, trail=0.08, head_angle=math.atan(3.0))
    return BicycleParams(
        name="seed",
        geometry=geometry,
        rear_wheel=Wheel(radius=0.3, mass=2.0, inertia_diametral=0.06, inertia_axial=0.12),
        rear_frame=Body(
            mass=15.0,
            com=(0.3, 0.0, 0.5),
            inertia=((9.2, 0.0, -2.4), (0.0, 11.0, 0.0), (-2.4, 0.0, 2.8)),
        ),
        front_frame=Body(
            mass=4.0,
            com=(0.9, 0.0, 0.7),
            inertia=((0.0546, 0.0, front_frame_ixz), (0.0, 0.06, 0.0), (front_frame_ixz, 0.0, 0.0114)),
        ),
        front_wheel=Wheel(radius=0.35, mass=3.0, inertia_diametral=0.14, inertia_axial=0.28),
        rider=Rider(
            mass=40.0,
            com=(0.3, 0.0, 1.2),
            inertia=((20.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)),
            hinge=(0.3, 0.0, 0.7),
        ),
        gravity=9.81,
    )


def _from_meijaard_frame(point_xz: Tuple[float, float]) -> Vector3:
    """Meijaard (x fwd, y right, z down) point in the x-z plane -> seed frame."""
    x, z = point_xz
    return (float(x), 0.0, -float(z))


def _from_meijaard_inertia(ixx: float, iyy: float, izz: float, ixz: float) -> Matrix3:
    """Meijaard tensor entries -> seed frame: ``D I D``, ``D = diag(1, -1, -1)``."""
    return ((ixx, 0.0, -ixz), (0.0, iyy, 0.0), (-ixz, 0.0, izz))


def meijaard2007() -> BicycleParams:
    """The benchmark bicycle of Meijaard et al. 2007, Table 1 (rigid rider).

    The rider is part of the rear body B, so there is no lean coordinate.
    """
    return BicycleParams(
        name="meijaard2007",
        geometry=Geometry(wheelbase=1.02, trail=0.08, head_angle=math.pi / 2 - math.pi / 10),
        rear_wheel=Wheel(radius=0.3, mass=2.0, inertia_diametral=0.0603, inertia_axial=0.12),
        rear_frame=Body(
            mass=85.0,
            com=_from_meijaard_frame((0.3, -0.9)),
            inertia=_from_meijaard_inertia(9.2, 11.0, 2.8, 2.4),
        ),
        front_frame=Body(
            mass=4.0,
            com=_from_meijaard_frame((0.9, -0.7)),
            inertia=_from_meijaard_inertia(0.05892, 0.06, 0.00708, -0.00756),
        ),
        front_wheel=Wheel(radius=0.35, mass=3.0, inertia_diametral=0.1405, inertia_axial=0.28),
        rider=None,
        gravity=9.81,
    )


#: Registry of named parameter sets: name -> factory.
PRESETS: Mapping[str, Callable[[], BicycleParams]] = {
    "seed": seed,
    "meijaard2007": meijaard2007,
}


def get_preset(name: str) -> BicycleParams:
    """Return the preset ``name``; raise :class:`UnknownPresetError` listing valid ones."""
    try:
        factory = PRESETS[name]
    except KeyError:
        raise UnknownPresetError(
            f"unknown parameter preset {name!r}; valid presets: {', '.join(sorted(PRESETS))} "
            "(or a TOML file, or bicycleparameters:NAME)"
        ) from None
    # presets are curated: their idealizations (the seed's rider) are documented, not warned about
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ParameterWarning)
        return factory()


# ---------------------------------------------------------------------------
# TOML files
# ---------------------------------------------------------------------------

_SECTIONS = {
    "geometry": (Geometry, {"wheelbase", "trail", "head_angle"}),
    "rear_wheel": (Wheel, {"radius", "mass", "inertia_diametral", "inertia_axial"}),
    "front_wheel": (Wheel, {"radius", "mass", "inertia_diametral", "inertia_axial"}),
    "rear_frame": (Body, {"mass", "com", "inertia"}),
    "front_frame": (Body, {"mass", "com", "inertia"}),
    "rider": (Rider, {"mass", "com", "inertia", "hinge"}),
}


def _section_message(section: str, msg: str) -> str:
    """``body.mass must ...`` -> ``[rear_frame] mass must ...``: name the section, not the class."""
    for prefix in ("body.", "wheel.", "rider.", "geometry."):
        if msg.startswith(prefix):
            return f"[{section}] {msg[len(prefix):]}"
    return f"[{section}] {msg}"


def build_section(section: str, cls, kwargs: Mapping):
    """``cls(**kwargs)`` with its errors and warnings naming ``section`` (e.g. ``[rear_frame] mass``)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ParameterWarning)
        try:
            obj = cls(**kwargs)
        except ParameterError as exc:
            raise ParameterError(_section_message(section, str(exc))) from None
    for w in caught:
        if issubclass(w.category, ParameterWarning):
            warnings.warn(_section_message(section, str(w.message)), w.category, stacklevel=3)
        else:  # pragma: no cover - not ours: pass on unchanged
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return obj


def _same_values(a, b) -> bool:
    """Equal nested tables, lists and tuples alike, numbers compared exactly (bools are not numbers)."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        return set(a) == set(b) and all(_same_values(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same_values(x, y) for x, y in zip(a, b))
    if isinstance(a, (bool, str)) or isinstance(b, (bool, str)):
        return type(a) is type(b) and a == b
    return a == b


def params_from_dict(data: Mapping, name: str = "custom") -> BicycleParams:
    """Build parameters from a nested mapping (the TOML schema).

    Raises
    ------
    ParameterError
        On missing or unknown keys and on non-physical values; the message
        names the section and field.
    """
    if not isinstance(data, Mapping):
        raise ParameterError(f"parameters must be a table, got {type(data).__name__}")
    allowed_top = set(_SECTIONS) | {"name", "gravity"}
    unknown = set(data) - allowed_top
    if unknown:
        raise ParameterError(
            f"unknown top-level key(s) {sorted(unknown)}; expected {sorted(allowed_top)}"
        )
    nm = data.get("name", name)
    if not isinstance(nm, str):
        raise ParameterError(f"name must be a string, got {type(nm).__name__} ({nm!r})")
    if nm in PRESETS and _same_values(data, get_preset(nm).to_dict()):
        return get_preset(nm)  # a curated preset stored as a table (e.g. in a saved run): no warnings
    kwargs: dict = {"name": nm, "gravity": data.get("gravity", 9.81)}
    for section, (cls, keys) in _SECTIONS.items():
        if section not in data:
            if section == "rider":
                kwargs["rider"] = None
                continue
            raise ParameterError(f"missing section [{section}]")
        table = data[section]
        if not isinstance(table, Mapping):
            raise ParameterError(f"[{section}] must be a table, got {type(table).__name__}")
        missing = keys - set(table)
        extra = set(table) - keys
        if missing:
            raise ParameterError(f"[{section}] is missing key(s) {sorted(missing)}")
        if extra:
            raise ParameterError(f"[{section}] has unknown key(s) {sorted(extra)}; expected {sorted(keys)}")
        kwargs[section] = build_section(section, cls, {k: table[k] for k in keys})
    return BicycleParams(**kwargs)


def load_params(path) -> BicycleParams:
    """Load parameters from a TOML file (schema: ``examples/params.toml``).

    Raises
    ------
    ParameterError
        If the file cannot be read, is not valid TOML, or holds bad values.
    """
    import tomllib

    p = Path(path)
    try:
        text = p.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read parameter file {str(p)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"parameter file {str(p)!r} is not valid TOML: {exc}") from None
    return params_from_dict(data, name=p.stem)


def resolve_params(spec, bp_data=None, lean_rider: bool = False) -> BicycleParams:
    """A :class:`BicycleParams` from a preset name, a TOML path, a bicycleparameters spec or an instance.

    Parameters
    ----------
    spec : BicycleParams or str
        An instance (returned as is), a preset name (:data:`PRESETS`), a
        ``.toml`` file, or ``bicycleparameters:NAME[+RIDER]``
        (:mod:`bike_pin.params.bicycleparameters`).
    bp_data : path, optional
        bicycleparameters data directory for ``bicycleparameters:NAME+RIDER``.
    lean_rider : bool
        With a bicycleparameters rider: split it at the hips onto a lean hinge.
    """
    if isinstance(spec, BicycleParams):
        if bp_data is not None or lean_rider:
            raise ParameterError("bp_data / lean_rider apply to bicycleparameters:NAME specs only")
        return spec
    if not isinstance(spec, (str, Path)):
        raise ParameterError(f"params must be a preset name, a TOML path or BicycleParams, got {type(spec).__name__}")
    s = str(spec)
    if s.startswith("bicycleparameters:"):
        from .bicycleparameters import resolve_spec  # the importer sits beside this module, above it

        return resolve_spec(s, bp_data, lean_rider)
    if bp_data is not None or lean_rider:
        raise ParameterError(f"--bp-data / --lean-rider apply to --params bicycleparameters:NAME only, not {s!r}")
    if s in PRESETS:
        return get_preset(s)
    if s.endswith(".toml") or Path(s).exists():
        return load_params(s)
    return get_preset(s)  # raises with the list of valid names


def dump_params_toml(params: BicycleParams) -> str:
    """TOML text of ``params`` in the schema read by :func:`load_params`."""
    d = params.to_dict()
    lines = [f'name = "{d.pop("name")}"', f"gravity = {d.pop('gravity')!r}", ""]

    def fmt(v):
        if isinstance(v, (tuple, list)):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return repr(float(v))

    for section in ("geometry", "rear_wheel", "rear_frame", "front_frame", "front_wheel", "rider"):
        if section not in d:
            continue
        lines.append(f"[{section}]")
        for k, v in d[section].items():
            lines.append(f"{k} = {fmt(v)}")
        lines.append("")
    return "\n".join(lines)
