"""The generator's input: the model's joint tree with its parameter-dependent numbers as symbols.

:func:`model_spec` flattens the numbers the dynamics depend on -- joint axes
and placements, body inertias, the placements of the two closure frames,
the wheel radii and gravity -- in a fixed order.  An entry that does not
change when the bicycle's parameters change is written as a constant (the
identity rotations, the structural zeros of a laterally symmetric bicycle);
every other entry becomes ``p[k]``, an input of the generated functions.
Which entries vary is found by rebuilding the model from two seeded
perturbations of the parameters: an entry equal in all three models is a
constant.  One generated backend therefore serves every parameter set with
the same *structure* (joint tree, index maps and constant entries): the
structure text is the key of the build, the numeric vector ``p`` is filled
at load time.

Which entries vary is a pure function of the parameter set, the model's numbers and the code that
builds the model from the parameters; it is kept in ``<cache_dir>/spec/`` (beside the compiled
builds, :func:`bike_pin.compiled.build.cache_dir`), keyed by all of them (:func:`varying_key`), so a
new process does not rebuild the two perturbed models (tens of milliseconds of a command-line run's
start, issue 23).  The physics never depends on the cache: an entry only decides which numbers are
constants of the generated code, and the values of those constants are part of the build's key.
"""
from __future__ import annotations

import hashlib
import json
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..kinematics import DEPENDENT_CONFIG
from ..model import BicycleModel, ModelError
from ..params import RESISTANCE_VECTOR, BicycleParams, ParameterError, ParameterWarning, params_from_dict
from ..util.files import OutputPathError, atomic_write

#: Pinocchio joint short names -> the generator's joint codes.
_JOINT_CODES = {"JointModelPX": "PX", "JointModelPY": "PY", "JointModelPZ": "PZ",
                "JointModelRX": "RX", "JointModelRY": "RY", "JointModelRZ": "RZ",
                "JointModelRevoluteUnaligned": "RU", "JointModelPrismaticUnaligned": "PU"}
#: Closure frames, in the generator's order.
CLOSURE_FRAMES = ("front_axle_R", "front_hub")
#: Bodies of the resistance and the normal forces, by the coordinate of their joint, in the
#: generator's order: the roots of the rear and front trees, the rear wheel, the rear frame (the
#: drag centre's body), the front frame and the front wheel.
RESISTANCE_BODIES = ("x_r", "x_f", "psi_r", "gamma", "delta", "psi_f")
#: Relative size of the parameter perturbations that reveal which numbers vary.
_PERTURBATION = 1e-4
#: Format of an entry of the cache of which numbers vary (bump when its layout or meaning changes).
VARYING_FORMAT = 1
#: The package sources (relative to the package root; folders taken whole) that map parameters to the
#: model's numbers: a change of any gives new keys.
VARYING_SOURCES = ("params", "model", "compiled/spec.py")
_SOURCES_DIGEST: list[str] = []


class UnsupportedModelError(ModelError):
    """The model has a joint type or feature the generator does not handle."""


@dataclass(frozen=True)
class ModelSpec:
    """The generator's input for one model.

    Attributes
    ----------
    text : str
        The specification file (structure only: constants and ``p<k>`` references).
    p : ndarray, shape (n_p,)
        Numeric values of the parameter entries for this bicycle.
    key : str
        SHA-256 of ``text``.
    """

    text: str
    p: np.ndarray
    key: str


def _tree_numbers(model: BicycleModel) -> tuple[list[str], list[float]]:
    """Joint codes/parents (structure tokens) and the flat list of numbers, in the spec's order."""
    pm = model.pin_model
    if np.any(np.asarray(pm.armature) != 0):
        raise UnsupportedModelError("joint armature is not supported by the generator")
    tokens: list[str] = []
    nums: list[float] = []
    for j in range(1, pm.njoints):
        short = pm.joints[j].shortname()
        if short not in _JOINT_CODES:
            raise UnsupportedModelError(f"joint {pm.names[j]!r} of type {short} is not supported; "
                                        f"supported: {', '.join(sorted(_JOINT_CODES))}")
        code = _JOINT_CODES[short]
        tokens.append(f"{pm.names[j]} {code} {pm.parents[j]}")
        if code in ("RU", "PU"):
            nums.extend(np.asarray(pm.joints[j].extract().axis, float))
        M = pm.jointPlacements[j]
        nums.extend(np.asarray(M.rotation).ravel())
        nums.extend(np.asarray(M.translation))
        I = pm.inertias[j]
        nums.append(float(I.mass))
        nums.extend(np.asarray(I.lever))
        nums.extend(np.asarray(I.inertia).ravel())
    for name in CLOSURE_FRAMES:
        fr = pm.frames[model.frame_ids[name]]
        tokens.append(f"{name} {fr.parentJoint}")
        nums.extend(np.asarray(fr.placement.rotation).ravel())
        nums.extend(np.asarray(fr.placement.translation))
    prm = model.params
    nums.extend([prm.rear_wheel.radius, prm.front_wheel.radius])
    nums.extend(np.asarray(pm.gravity.linear))
    nums.extend(np.asarray(model.drag_offset, float))
    return tokens, [float(x) for x in nums]


def _perturbed(params: BicycleParams, seed: int) -> BicycleParams:
    """The parameters with every number scaled by ``1 +- _PERTURBATION * u``, ``u`` in [1, 2).

    Scaled up, or down if that leaves the valid range (a value on a bound).

    Raises
    ------
    UnsupportedModelError
        If neither perturbation is a valid parameter set.
    """
    for sign in (1.0, -1.0):
        try:
            return _scaled(params, seed, sign)
        except ParameterError:
            continue
    raise UnsupportedModelError("no valid perturbation of the parameters (values on the bounds of their ranges); "
                                "cannot tell which numbers of the model are parameters")


def _scaled(params: BicycleParams, seed: int, sign: float) -> BicycleParams:
    rng = np.random.default_rng(seed)

    def walk(x):
        if isinstance(x, dict):
            return {k: (v if k == "name" else walk(v)) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            if len(x) and all(isinstance(r, (list, tuple)) and len(r) == len(x) for r in x):
                # a symmetric matrix (inertia) stays symmetric
                n = len(x)
                f = 1.0 + sign * _PERTURBATION * (1.0 + rng.random((n, n)))
                f = np.triu(f) + np.triu(f, 1).T
                return [[float(x[i][j]) * f[i, j] for j in range(n)] for i in range(n)]
            return [walk(v) for v in x]
        if isinstance(x, (int, float)) and not isinstance(x, bool):
            return float(x) * (1.0 + sign * _PERTURBATION * (1.0 + rng.random()))
        return x

    with warnings.catch_warnings():
        # the perturbed set is only a probe of which numbers vary: its plausibility (a thin disc on the
        # triangle inequality's boundary may cross it) is not the user's to be warned about
        warnings.simplefilter("ignore", ParameterWarning)
        table = params.to_dict()
        table.pop("resistance", None)  # an input of the generated functions, not a number of the model
        return params_from_dict(walk(table), name=params.name)


def sources_digest() -> str:
    """SHA-256 of the sources in :data:`VARYING_SOURCES` (read once per process)."""
    if not _SOURCES_DIGEST:
        root = Path(__file__).resolve().parents[1]
        h = hashlib.sha256()
        for rel in VARYING_SOURCES:
            path = root / rel
            for f in [path] if path.is_file() else sorted(path.rglob("*.py")):
                h.update(str(f.relative_to(root)).encode() + b"\0" + f.read_bytes() + b"\0")
        _SOURCES_DIGEST.append(h.hexdigest())
    return _SOURCES_DIGEST[0]


def varying_key(model: BicycleModel, tokens: list[str], base: list[float]) -> str:
    """The key of which of the numbers ``base`` of ``model`` vary: the parameter set, the numbers, the code.

    The parameter set's table (its name and resistance left out: neither is a number of the model),
    the joint tree's tokens and numbers (``repr``: the same doubles), Pinocchio's version and
    :func:`sources_digest`.
    """
    import pinocchio

    table = model.params.to_dict()
    table.pop("name", None)
    table.pop("resistance", None)
    text = json.dumps([VARYING_FORMAT, table, tokens, [repr(float(x)) for x in base], pinocchio.__version__,
                       sources_digest()], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def perturbed_varying(model: BicycleModel, tokens: list[str], base: list[float], build_numpy_model) -> np.ndarray:
    """Which entries of ``base`` change when the parameters do: two seeded perturbations, rebuilt."""
    varying = np.zeros(len(base), bool)
    for seed in (1, 2):
        t2, other = _tree_numbers(build_numpy_model(_perturbed(model.params, seed)))
        if t2 != tokens or len(other) != len(base):
            raise UnsupportedModelError("the joint tree changes with the parameter values")
        varying |= np.asarray(other) != np.asarray(base)
    return varying


def varying_numbers(model: BicycleModel, tokens: list[str], base: list[float], build_numpy_model) -> np.ndarray:
    """:func:`perturbed_varying`, read back from ``<cache_dir>/spec/`` when it was found before.

    An entry that cannot be read, or is not one for this key, is found again and rewritten; a cache
    directory that cannot be written leaves the value in this process only.
    """
    from .build import cache_dir

    key = varying_key(model, tokens, base)
    path = cache_dir() / "spec" / f"varying-{key[:32]}.json"
    try:
        doc = json.loads(path.read_text())
        mask = doc["varying"]
        if (doc.get("format") == VARYING_FORMAT and doc.get("key") == key and isinstance(mask, list)
                and len(mask) == len(base) and all(isinstance(x, bool) for x in mask)):
            return np.array(mask, bool)
    except (OSError, ValueError, KeyError, TypeError):
        pass
    varying = perturbed_varying(model, tokens, base, build_numpy_model)
    text = json.dumps({"format": VARYING_FORMAT, "key": key, "varying": [bool(x) for x in varying]})
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(path, lambda f: f.write(text.encode()))
    except (OSError, OutputPathError):
        pass
    return varying



def model_spec(model: BicycleModel, build_numpy_model) -> ModelSpec:
    """The generator's specification of ``model`` and its numeric parameter vector.

    Parameters
    ----------
    model : BicycleModel
    build_numpy_model : callable ``(BicycleParams) -> BicycleModel``
        Builds a model without a compiled backend (for the perturbed parameters).
    """
    tokens, base = _tree_numbers(model)
    varying = varying_numbers(model, tokens, base, build_numpy_model)
    refs: list[str] = []
    p: list[float] = []
    for value, var in zip(base, varying):
        if var:
            refs.append(f"p{len(p)}")
            p.append(value)
        else:
            refs.append(repr(value))
    pos = iter(refs)

    def take(n):
        return " ".join(next(pos) for _ in range(n))

    pm = model.pin_model
    idx = model.idx
    lines = ["bike_pin_spec 2",
             f"nq {model.nq} ns {model.n_speeds} nt {model.n_tau} np {len(p)}",
             "seed_of_pin " + " ".join(map(str, model.seed_of_pin)),
             "pin_pos " + " ".join(map(str, model.pin_pos)),
             "k_pin " + " ".join(map(str, model.k_pin)),
             "d_pin " + " ".join(map(str, model.d_pin)),
             "tau_pin " + " ".join(map(str, model.tau_pin)),
             "dep " + " ".join(str(idx[n]) for n in DEPENDENT_CONFIG),
             "roll " + " ".join(str(c) for cols in model.roll_cols for c in cols),
             "shift " + " ".join(str(idx[n]) for n in ("x_r", "y_r", "x_f", "y_f")),
             f"njoints {pm.njoints - 1}"]
    for j, tok in enumerate(tokens[: pm.njoints - 1], start=1):
        code = tok.split()[1]
        axis = take(3) + " " if code in ("RU", "PU") else ""
        lines.append(f"joint {tok} {axis}{take(12)} inertia {take(13)}")
    for tok in tokens[pm.njoints - 1:]:
        lines.append(f"frame {tok} {take(12)}")
    lines.append(f"radii {take(2)}")
    lines.append(f"gravity {take(3)}")
    lines.append("bodies " + " ".join(str(model.joint_ids[n]) for n in RESISTANCE_BODIES))
    lines.append(f"drag {take(3)}")
    lines.append(f"resistance {len(RESISTANCE_VECTOR)} " + " ".join(RESISTANCE_VECTOR))
    lines.append("end")
    text = "\n".join(lines) + "\n"
    return ModelSpec(text=text, p=np.array(p), key=hashlib.sha256(text.encode()).hexdigest())
