r"""The resistance to motion: rolling resistance, air drag, tyre pivot friction and viscous damping.

The seed assumes "the absence of dissipative forces" (Sec. 5); a :class:`Resistance` in
:class:`~bike_pin.params.BicycleParams` adds them.  Its default has every force coefficient zero:
every preset, every saved run and every published number stay as they are, and the dynamics take
exactly the conservative path (:attr:`Resistance.is_zero`).

The model, wheel :math:`i \in \{r, f\}` of radius :math:`R_i` with the normal force :math:`N_i`,
angular velocity :math:`\boldsymbol\omega_i` and axle :math:`\mathbf a_i` (unit vector, world
axes), :math:`\mathbf e_z` the ground normal (how the forces enter the dynamics is in
:mod:`bike_pin.dynamics.resistance`, the normal forces in :mod:`bike_pin.dynamics.normal_forces`):

* **rolling resistance**: the normal force acts a distance :math:`C_{rr} R_i` ahead of the contact
  point, a torque on the wheel about its axle

  .. math::

     \mathbf T_i = -C_{rr} R_i N_i \tanh\!\left(\frac{\boldsymbol\omega_i \cdot \mathbf a_i}{\varepsilon_r}\right)
     \mathbf a_i .

  It is not a horizontal force at the contact: that would do no work on a wheel that rolls
  without slipping.  Its power is :math:`-C_{rr} N_i V` in straight rolling at speed :math:`V`;
* **air drag** at the drag centre :math:`P`, fixed in the rear frame at the combined mass centre of
  the rear frame and the rider in the upright configuration (the rider's lean does not move it),
  against the air-relative velocity:

  .. math::

     \mathbf F = -k\, \lVert\mathbf v_\mathrm{rel}\rVert_\varepsilon\, \mathbf v_\mathrm{rel}, \qquad
     k = \tfrac12 \rho\, C_dA, \qquad
     \mathbf v_\mathrm{rel} = \mathbf v_P - \mathbf v_\mathrm{wind}, \qquad
     \lVert\mathbf v\rVert_\varepsilon = \sqrt{\mathbf v \cdot \mathbf v + \varepsilon_d^2},

  with :math:`\mathbf v_\mathrm{wind} = (-v_\mathrm{head}, 0, 0)` (``head_wind``, world axes:
  still air by default);
* **tyre pivot (spin, scrub) friction**: the contact patch resists the wheel's spin about the
  ground normal, :math:`w_i = \boldsymbol\omega_i \cdot \mathbf e_z`.  A patch that does not roll
  pivots by sliding: the Coulomb twisting moment of a circular patch of radius :math:`r_p` at
  complete slip is :math:`M_{\max} = \mu_p r_p c N_i`, with :math:`c = 2/3` for a uniform pressure
  (:math:`\int \mu p r \, dA` over the disc) and :math:`c = 3\pi/16` for a Hertzian pressure
  (J. L. Lubkin, "The torsion of elastic spheres in contact", J. Appl. Mech. 18 (1951) 183-187;
  K. L. Johnson, *Contact Mechanics*, Cambridge University Press 1985, Ch. 7 "Tangential loading
  and sliding contact", on the torsion of spheres in contact).  A pneumatic tyre carries its
  load at about its inflation pressure :math:`p`, so ``uniform`` is the default and
  :math:`r_p \approx \sqrt{N / (\pi p)}`.  A rolling patch renews itself: its material stays in
  contact for a rolling distance of the patch's size, so a spin slower than the rolling speed
  over a length :math:`l_p` is taken up elastically (the brush model of tyre mechanics: turn
  slip and camber spin give a moment that grows with :math:`w l_p / V` and saturates at the
  sliding limit; H. B. Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., Butterworth-Heinemann
  2012, the chapters on the brush model and turn slip [NC]).  The law, smooth everywhere:

  .. math::

     \mathbf M_i = -\mu_p r_p c\, N_i \tanh\!\left(\frac{w_i}{\sqrt{\varepsilon_p^2 + (V_i / l_p)^2}}\right)
     \mathbf e_z, \qquad V_i = R_i\, \boldsymbol\omega_i \cdot \mathbf a_i .

  At rest it is Coulomb pivoting, :math:`\tanh(w_i / \varepsilon_p)`; rolling at
  :math:`|V_i| \gg |w_i| l_p` it is the linear moment :math:`-M_{\max} w_i l_p / |V_i|`.  Without the
  fade (:math:`l_p` large) a leaning wheel's camber spin :math:`\dot\psi \sin(\text{lean})` would
  be resisted by full sliding friction at any speed, which makes the benchmark bicycle fall from
  its self-stable 4.6 m/s within 1.5 s; :math:`l_p \approx r_p^2 / d` with :math:`d` the tread's
  shear deflection at sliding (~1.5 mm): 0.1 m for :math:`r_p` = 12.5 mm (an estimate, not a
  measurement);
* **viscous damping**: a torque :math:`-c_\delta \dot\delta` on the steer and
  :math:`-c_\rho \dot\rho` on the rider's lean (the rider's arms and trunk), and on each wheel a
  torque against its spin relative to the frame that carries it (bearings; the reaction acts on
  that frame, the rear frame for the rear wheel, the front frame for the front one):

  .. math::

     \mathbf T^b_i = -c_b\, w^b_i\, \mathbf a_i, \qquad
     w^b_i = (\boldsymbol\omega_i - \boldsymbol\omega_{\mathrm{frame}(i)}) \cdot \mathbf a_i .

The :math:`\tanh` and :math:`\lVert\cdot\rVert_\varepsilon` are the Coulomb laws' sign and the
speed smoothed near zero (:math:`\varepsilon_r`, :math:`\varepsilon_p` in rad/s,
:math:`\varepsilon_d` in m/s) so that the right-hand side stays smooth and its exact Jacobian
exists: the smoothing fades the Coulomb laws out below those rates and changes nothing above a
few of them (``tanh(20) == 1`` in double precision).

Named sets (:data:`RESISTANCE_PRESETS`): ``none`` (zero) and ``road``.  Sources of ``road``
(checked against the project's research notes; [C] read in the source, [S] read in a source
quoting it, [NC] commonly quoted but not read, [D] derived here):

* ``rolling_coefficient = 0.004``: a good tyre on smooth asphalt; the Analytic Cycling "Forces
  on Rider" defaults and The Engineering ToolBox "Rolling Resistance" list 0.004 for an asphalt
  road, 0.008 for a rough paved one [C, secondary]; 0.005 is typical of city tyres (range
  0.003-0.008; D. G. Wilson, *Bicycling Science*, 3rd ed., MIT Press 2004, ch. 5 [NC]);
* ``drag_area = 0.5`` m^2: an upright city rider, hands on the bars, range 0.4-0.6 m^2 (Wilson
  2004 [NC]; the drag coefficients by position of the Cycling Power Lab primer and the review
  of P. Debraux et al., "Aerodynamic drag in cycling: methods of assessment", Sports
  Biomechanics 10 (2011) 197-218 [C, methods only]);
* ``air_density = 1.225`` kg/m^3: the ISA at sea level, 15 degC, 101 325 Pa (ICAO Doc 7488,
  U.S. Standard Atmosphere 1976) [C];
* ``pivot_friction = 0.8``: sliding friction of rubber on dry asphalt: the peak friction of a
  bicycle tyre on dry asphalt is about 1.0 (M. Hjort, A. Niska, VTI rapport 952, 2018 [C]) and
  sliding (locked-wheel) friction is 0.6-0.75 of the peak for motorcycle tyres (peak 1.2,
  locked 0.7-0.9: TRL report PPR496 [C]);
* ``patch_radius = 0.0125`` m: the membrane rule ``A = N / p`` (a bicycle tyre carries its load
  by its air pressure [NC as a measurement]) for the seed's static front load ``N = 223 N`` at
  ``p = 450 kPa``, ``r_p = sqrt(A / pi)`` [D]; patches of 10-25 mm for 350-450 N at 3-7 bar;
* ``pivot_length = 0.1`` m (the estimate above [D]); the twisting-moment factors 2/3 and
  3 pi / 16 are [D] (integrals checked numerically, ``tests/test_resistance.py``), Lubkin 1951
  [C]; Johnson's section number on the torsion of spheres (7.4 or 7.5) is [NC];
* no damping: the rider's arms and trunk are the rider's, not the road's (give them with
  ``steer_damping``, ``lean_damping``; the steer bearings of J. K. Moore's instrumented bicycle
  measured 0.34 N m s/rad viscous plus 0.15 N m Coulomb, unloaded: *Human Control of a
  Bicycle*, PhD thesis, UC Davis 2012, "Bearing Friction" [C]); wheel bearings are ~8e-4 N m
  s/rad (Martin et al., J. Appl. Biomech. 14 (1998) 276: 0.0087 N per m/s at the tyre [S]).
"""
from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from . import validation as _v
from .validation import ParameterError

#: Twisting-moment factor ``c`` of a circular patch at complete slip, ``M = c mu N r_p``:
#: uniform pressure (the integral of ``mu p r`` over the disc) and Hertzian pressure (Lubkin 1951).
PRESSURE_FACTORS = {"uniform": 2.0 / 3.0, "hertz": 3.0 * math.pi / 16.0}

#: The entries of the resistance vector, in order: the inputs ``r`` of the generated functions of
#: the compiled backend (:mod:`bike_pin.compiled`), and what the numpy path reads
#: (:meth:`Resistance.vector`).
RESISTANCE_VECTOR = ("rolling_coefficient", "drag_coefficient", "wind_x", "wind_y", "pivot_arm",
                     "steer_damping", "lean_damping", "bearing_damping", "rolling_smoothing",
                     "pivot_smoothing", "drag_smoothing", "pivot_length")

#: The causes of dissipation, in the order of the integrated dissipated energies
#: (:class:`bike_pin.simulation.SimulationResult` ``dissipation`` columns).
DISSIPATION_CAUSES = ("rolling", "air", "pivot", "damping")


@dataclass(frozen=True)
class Resistance:
    """Resistance to motion (see the module docstring for the model and the sources).

    Attributes
    ----------
    rolling_coefficient : float
        ``Crr`` [-]: each wheel's normal force acts ``Crr R`` ahead of its contact point.
    drag_area : float
        ``CdA`` [m^2]: drag coefficient times frontal area of bicycle and rider.
    air_density : float
        ``rho`` [kg/m^3].
    head_wind : float
        Wind speed against the initial heading [m/s]: the air moves at ``(-head_wind, 0, 0)``
        (world axes); negative for a tail wind.
    pivot_friction : float
        ``mu_p`` [-]: friction coefficient of the contact patch in pivoting.
    patch_radius : float
        ``r_p`` [m]: radius of the (circular) contact patch.
    patch_pressure : {"uniform", "hertz"}
        Pressure distribution over the patch: the factor ``c`` of the twisting moment
        (:data:`PRESSURE_FACTORS`).
    pivot_length : float
        ``l_p`` [m]: rolling faster than ``|omega . e_z| l_p``, the patch takes the spin up
        elastically and the pivot moment fades as ``l_p / V``.
    steer_damping : float
        ``c_delta`` [N m s/rad]: viscous torque ``-c_delta delta_dot`` on the steer.
    lean_damping : float
        ``c_rho`` [N m s/rad]: viscous torque ``-c_rho rho_dot`` on the rider's lean.
    bearing_damping : float
        ``c_b`` [N m s/rad]: viscous torque on each wheel's spin relative to its frame.
    rolling_smoothing, pivot_smoothing : float
        ``eps_r``, ``eps_p`` [rad/s]: the Coulomb laws' sign is ``tanh(rate / eps)``.
    drag_smoothing : float
        ``eps_d`` [m/s]: ``|v| = sqrt(v . v + eps_d^2)`` in the drag law.
    """

    rolling_coefficient: float = 0.0
    drag_area: float = 0.0
    air_density: float = 1.225
    head_wind: float = 0.0
    pivot_friction: float = 0.0
    patch_radius: float = 0.0
    patch_pressure: str = "uniform"
    pivot_length: float = 0.1
    steer_damping: float = 0.0
    lean_damping: float = 0.0
    bearing_damping: float = 0.0
    rolling_smoothing: float = 0.1
    pivot_smoothing: float = 0.1
    drag_smoothing: float = 1e-3

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            if f.name == "patch_pressure":
                continue
            object.__setattr__(self, f.name, _v.resistance_value(f"resistance.{f.name}", getattr(self, f.name)))
        if not isinstance(self.patch_pressure, str) or self.patch_pressure not in PRESSURE_FACTORS:
            raise ParameterError(f"resistance.patch_pressure must be one of {', '.join(PRESSURE_FACTORS)}, "
                                 f"got {self.patch_pressure!r}")
        for msg in _v.resistance_plausibility(self):
            _v.warn(msg)

    # -- derived coefficients -------------------------------------------------------------------
    @property
    def is_zero(self) -> bool:
        """True if no force acts: the dynamics take the conservative path (bit for bit the seed's model)."""
        return (self.rolling_coefficient == 0.0 and self.drag_coefficient == 0.0 and self.pivot_arm == 0.0
                and self.steer_damping == 0.0 and self.lean_damping == 0.0 and self.bearing_damping == 0.0)

    @property
    def drag_coefficient(self) -> float:
        """``k = rho CdA / 2`` [kg/m]: the drag is ``-k |v_rel| v_rel``."""
        return 0.5 * self.air_density * self.drag_area

    @property
    def pivot_arm(self) -> float:
        """``mu_p r_p c`` [m]: the pivot moment is this times the normal force."""
        return self.pivot_friction * self.patch_radius * PRESSURE_FACTORS[self.patch_pressure]

    def vector(self) -> tuple[float, ...]:
        """The values of :data:`RESISTANCE_VECTOR`, in its order."""
        values = {"wind_x": 0.0 - self.head_wind, "wind_y": 0.0}
        return tuple(float(values[n]) if n in values else float(getattr(self, n)) for n in RESISTANCE_VECTOR)

    # -- tables -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        """The ``[resistance]`` table: field -> value."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, table: Mapping, where: str = "[resistance]") -> Resistance:
        """A resistance from a (partial) table; missing keys keep their defaults, unknown keys are errors."""
        if not isinstance(table, Mapping):
            raise ParameterError(f"{where} must be a table, got {type(table).__name__}")
        keys = {f.name for f in dataclasses.fields(cls)}
        extra = set(table) - keys
        if extra:
            raise ParameterError(f"{where} has unknown key(s) {sorted(extra)}; expected some of {sorted(keys)}")
        try:
            return cls(**dict(table))
        except ParameterError as exc:
            msg = str(exc)
            raise ParameterError(f"{where} {msg[len('resistance.'):] if msg.startswith('resistance.') else msg}") \
                from None

    def replace(self, **changes) -> Resistance:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)


def none() -> Resistance:
    """No resistance: the seed's conservative model."""
    return Resistance()


def road() -> Resistance:
    """Asphalt and an upright rider (values and sources in the module docstring)."""
    return Resistance(rolling_coefficient=0.004, drag_area=0.5, air_density=1.225, pivot_friction=0.8,
                      patch_radius=0.0125, patch_pressure="uniform")


#: Named resistance sets: name -> factory.
RESISTANCE_PRESETS: dict[str, Callable[[], Resistance]] = {"none": none, "road": road}


class UnknownResistanceError(ParameterError):
    """A resistance set that is neither a name of :data:`RESISTANCE_PRESETS` nor a TOML file."""


def load_resistance(path) -> Resistance:
    """The ``[resistance]`` table of a TOML file (a parameter file or a file of that table alone).

    Raises
    ------
    ParameterError
        The file cannot be read, is not TOML, has no ``[resistance]`` table or bad values.
    """
    import tomllib

    p = Path(path)
    try:
        text = p.read_bytes()
    except OSError as exc:
        raise ParameterError(f"cannot read resistance file {str(p)!r}: {exc.strerror}") from None
    try:
        data = tomllib.loads(text.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ParameterError(f"resistance file {str(p)!r} is not valid TOML: {exc}") from None
    if "resistance" not in data:
        raise ParameterError(f"resistance file {str(p)!r} has no [resistance] table")
    return Resistance.from_dict(data["resistance"], where=f"[resistance] of {str(p)!r}:")


def resolve_resistance(spec) -> Resistance:
    """A :class:`Resistance` from an instance, a name of :data:`RESISTANCE_PRESETS` or a TOML file path.

    Raises
    ------
    UnknownResistanceError
        ``spec`` is neither a known name nor an existing file (the message lists the names).
    """
    if isinstance(spec, Resistance):
        return spec
    if not isinstance(spec, (str, Path)):
        raise UnknownResistanceError(f"resistance must be a name ({', '.join(RESISTANCE_PRESETS)}), a TOML file "
                                     f"or a Resistance, got {type(spec).__name__}")
    s = str(spec)
    if s in RESISTANCE_PRESETS:
        return RESISTANCE_PRESETS[s]()
    if s.endswith(".toml") or Path(s).is_file():
        return load_resistance(s)
    raise UnknownResistanceError(f"unknown resistance set {s!r}; valid: {', '.join(RESISTANCE_PRESETS)} "
                                 "or a TOML file with a [resistance] table")


__all__ = ["DISSIPATION_CAUSES", "PRESSURE_FACTORS", "RESISTANCE_PRESETS", "RESISTANCE_VECTOR", "Resistance",
           "UnknownResistanceError", "load_resistance", "none", "resolve_resistance", "road"]
