"""The replay's scene as meshcat commands: the URDF's visual geometry, ground, grid, trace, camera.

The scene is the URDF's visual geometry (``bike_pin.model.urdf``), a ground plane with a 1 m grid,
the trace of the rear contact point (growing with time) and a camera that follows the bicycle (by
shifting the scene: meshcat's orbit controls always aim at the origin).  :class:`Scene` lowers it
to the msgpack-ready commands that a meshcat server would send over its websocket.
"""
from __future__ import annotations

import math

import numpy as np

from .frames import check_result, choose_fps, resample, wheel_rate_max
from .limits import FPS_RANGE, SPEED_RANGE

#: Colours of the scene elements that are not part of the URDF (RGB 0..1).
GROUND_COLOR = (0.86, 0.87, 0.84)
GRID_COLOR = (0.62, 0.63, 0.60)
TRACE_COLOR = (0.45, 0.10, 0.55)

_CAMERA_OFFSET = np.array([-1.6, 2.9, 1.5])  # camera relative to its target, world frame [m]
_CAMERA_TARGET_HEIGHT = 0.7  # [m]
FOLLOW_NODES = ("/bike", "/ground", "/trace")  # shifted so that the camera follows the bicycle


def require_meshcat():
    """The ``meshcat`` module, or an ImportError that names the package to install."""
    try:
        import meshcat  # noqa: F401
        import meshcat.geometry  # noqa: F401
        import umsgpack  # noqa: F401
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "the browser replay needs the 'meshcat' package (pip install 'bike_pin[viewer]'); "
            f"import failed: {exc}"
        ) from exc
    import meshcat

    return meshcat


def _load_model(result):
    params = (result.meta or {}).get("params", "seed")
    try:
        return result.build_model()
    except Exception as exc:
        raise ValueError(f"cannot rebuild the model of this run (params={params!r}): {exc}") from exc


class RawCommand:
    """An already lowered meshcat command (for ``ViewerWindow.send``)."""

    def __init__(self, cmd: dict):
        self.cmd = cmd

    def lower(self) -> dict:
        return self.cmd


def _f32(a):
    import umsgpack

    return umsgpack.Ext(0x17, np.ascontiguousarray(a, dtype=np.float32).tobytes())


def _hex(rgb) -> int:
    r, g, b = (int(round(255 * max(0.0, min(1.0, c)))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _geom_object(go):
    """Meshcat object for a Pinocchio GeometryObject (primitives only); intrinsic transform (4, 4)."""
    import meshcat.geometry as mg

    geom = go.geometry
    kind = type(geom).__name__
    T = np.eye(4)
    if kind == "Cylinder":
        g = mg.Cylinder(2.0 * geom.halfLength, geom.radius)
        T[:3, :3] = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # three.js cylinders run along y
    elif kind == "Box":
        g = mg.Box(list(2.0 * np.asarray(geom.halfSide)))
    elif kind == "Sphere":
        g = mg.Sphere(geom.radius)
    else:
        raise ValueError(f"visual geometry '{go.name}' is a {kind}; the replay draws cylinders, boxes, spheres")
    color = np.asarray(go.meshColor, float)
    mat = mg.MeshLambertMaterial(color=_hex(color), opacity=float(color[3]),
                                 transparent=bool(color[3] < 1.0))
    return mg.Mesh(g, mat), T


def _ribbon(xy, width: float = 0.03, z: float = 0.006):
    """Flat strip of ``width`` [m] along the polyline ``xy`` (M, 2) [m] at height ``z``."""
    import meshcat.geometry as mg

    xy = np.asarray(xy, float)
    d = np.gradient(xy, axis=0) if len(xy) > 1 else np.array([[1.0, 0.0]])
    n = np.linalg.norm(d, axis=1, keepdims=True)
    d = np.where(n > 1e-12, d / np.maximum(n, 1e-12), np.array([1.0, 0.0]))
    side = 0.5 * width * np.column_stack([-d[:, 1], d[:, 0]])
    if len(xy) == 1:
        xy = np.vstack([xy - 0.5 * width * d, xy + 0.5 * width * d])
        side = np.vstack([side, side])
    left, right = xy + side, xy - side
    m = len(xy)
    verts = np.empty((2 * m, 3))
    verts[0::2, :2], verts[1::2, :2] = left, right
    verts[:, 2] = z
    faces = []
    for i in range(m - 1):
        a, b, c, e = 2 * i, 2 * i + 1, 2 * i + 2, 2 * i + 3
        faces += [[a, b, c], [b, e, c]]
    return mg.TriangularMeshGeometry(verts, np.array(faces, dtype=np.int64))


def _set_object(path, obj):
    from meshcat.commands import SetObject
    from meshcat.path import Path

    return SetObject(obj, path=Path(tuple(p for p in path.split("/") if p))).lower()


def _set_transform(path, T):
    return {"type": "set_transform", "path": path, "matrix": _f32(np.asarray(T, float).T.ravel())}


def set_property(path, key, value):
    return {"type": "set_property", "path": path, "property": key, "value": value}


class Scene:
    """Visual model of a run plus everything derived from its key frames."""

    def __init__(self, result, fps: float | None, speed: float):
        import pinocchio as pin

        check_result(result)
        lo, hi = SPEED_RANGE
        if not (isinstance(speed, (int, float)) and math.isfinite(speed) and lo <= speed <= hi):
            raise ValueError(f"playback speed must be in [{lo:g}, {hi:g}], got {speed!r}")
        self.model = _load_model(result)
        missing = [n for n in self.model.q_names if n not in result.q_names]
        if missing:
            raise ValueError(f"run lacks the coordinates {missing} of its model")
        order = [list(result.q_names).index(n) for n in self.model.q_names]
        self.omega_max = wheel_rate_max(result)
        if fps is None:
            fps = choose_fps(self.omega_max, speed)
        if not (isinstance(fps, (int, float)) and math.isfinite(fps) and FPS_RANGE[0] <= fps <= FPS_RANGE[1]):
            raise ValueError(f"fps must be in [{FPS_RANGE[0]:g}, {FPS_RANGE[1]:g}], got {fps!r}")
        self.fps, self.speed = float(fps), float(speed)
        self.times, qs = resample(result, self.fps, self.speed)
        self.q = qs[:, order]  # model's seed order
        self.t0 = float(np.asarray(result.t, float)[0])
        self.pin = pin
        self.gmodel = pin.buildGeomFromUrdfString(self.model.pin_model, self.model.urdf, pin.GeometryType.VISUAL)
        names = list(self.model.q_names)
        self.xy_r = self.q[:, [names.index("x_r"), names.index("y_r")]]
        if "x_f" in names:
            self.xy_f = self.q[:, [names.index("x_f"), names.index("y_f")]]
        else:
            self.xy_f = self.xy_r

    def poses(self, per_geometry: bool = False):
        """World poses per key frame: {node name: (positions (K, 3) [m], quaternions (K, 4) x-y-z-w)}.

        Nodes are the joints that carry geometry (HTML scene) or, with
        ``per_geometry``, the geometry objects themselves (Pinocchio's
        ``MeshcatVisualizer`` layout used by the live viewer).
        """
        pin = self.pin
        pm = self.model.pin_model
        data = pm.createData()
        gdata = pin.GeometryData(self.gmodel)
        K = len(self.times)
        if per_geometry:
            keys = [(go.name, i) for i, go in enumerate(self.gmodel.geometryObjects)]
        else:
            keys = [(pm.names[j], j) for j in sorted({go.parentJoint for go in self.gmodel.geometryObjects})]
        pos = {name: np.empty((K, 3)) for name, _ in keys}
        quat = {name: np.empty((K, 4)) for name, _ in keys}
        for k, qk in enumerate(self.q):
            pin.forwardKinematics(pm, data, self.model.to_pin(qk))
            if per_geometry:
                pin.updateGeometryPlacements(pm, data, self.gmodel, gdata)
            for name, i in keys:
                M = gdata.oMg[i] if per_geometry else data.oMi[i]
                pos[name][k] = M.translation
                quat[name][k] = pin.Quaternion(M.rotation).coeffs()  # x, y, z, w as three.js
        return {name: (pos[name], quat[name]) for name, _ in keys}

    def camera_targets(self):
        mid = 0.5 * (self.xy_r + self.xy_f)
        return np.column_stack([mid, np.full(len(mid), _CAMERA_TARGET_HEIGHT)])

    def static_commands(self, root="/bike") -> list[dict]:
        """Ground, grid, trace chunks, bicycle geometry and camera set-up."""
        import meshcat.geometry as mg

        cmds = [set_property("/Grid", "visible", False), set_property("/Axes", "visible", False),
                set_property("/Background", "top_color", [0.93, 0.95, 0.97]),
                set_property("/Background", "bottom_color", [0.80, 0.84, 0.88])]
        lo = np.minimum(self.xy_r.min(0), self.xy_f.min(0)) - 12.0
        hi = np.maximum(self.xy_r.max(0), self.xy_f.max(0)) + 12.0
        lo, hi = np.floor(lo), np.ceil(hi)
        size = hi - lo
        cmds.append(_set_object("/ground/plane", mg.Mesh(
            mg.Box([size[0], size[1], 0.02]), mg.MeshBasicMaterial(color=_hex(GROUND_COLOR)))))
        T = np.eye(4)
        T[:3, 3] = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), -0.012]  # top face at z = -2 mm
        cmds.append(_set_transform("/ground/plane", T))
        # grid lines every metre as flat strips (WebGL lines are 1 px and flicker on the plane)
        verts, faces = [], []
        hw = 0.008
        for x in np.arange(lo[0], hi[0] + 0.5):
            verts += [[x - hw, lo[1], 0.0], [x + hw, lo[1], 0.0], [x + hw, hi[1], 0.0], [x - hw, hi[1], 0.0]]
        for y in np.arange(lo[1], hi[1] + 0.5):
            verts += [[lo[0], y - hw, 0.0], [hi[0], y - hw, 0.0], [hi[0], y + hw, 0.0], [lo[0], y + hw, 0.0]]
        for i in range(0, len(verts), 4):
            faces += [[i, i + 1, i + 2], [i, i + 2, i + 3]]
        cmds.append(_set_object("/ground/grid", mg.Mesh(
            mg.TriangularMeshGeometry(np.array(verts), np.array(faces, dtype=np.int64)),
            mg.MeshBasicMaterial(color=_hex(GRID_COLOR), side=2))))
        # rear-contact trace, in chunks revealed as time goes by
        self.trace_chunks = self._trace_chunks()
        trace_mat = mg.MeshBasicMaterial(color=_hex(TRACE_COLOR))
        for i, (k0, k1) in enumerate(self.trace_chunks):
            cmds.append(_set_object(f"/trace/c{i:04d}", mg.Mesh(_ribbon(self.xy_r[k0:k1 + 1]), trace_mat)))
        # the bicycle: a node per joint, each geometry at its fixed placement in it
        pm = self.model.pin_model
        for go in self.gmodel.geometryObjects:
            obj, intrinsic = _geom_object(go)
            path = f"{root}/{pm.names[go.parentJoint]}/{go.name}"
            cmds.append(_set_object(path, obj))
            cmds.append(_set_transform(path, go.placement.homogeneous @ intrinsic))
        # camera: at a fixed offset from the orbit target (the world origin, see animation_command)
        off = _CAMERA_OFFSET  # world (x, y, z) -> the camera's y-up frame (x, z, -y)
        cmds.append(set_property("/Cameras/default/rotated/<object>", "position",
                                  [float(off[0]), float(off[2]), float(-off[1])]))
        return cmds

    def _trace_chunks(self, seconds: float = 0.25):
        n = len(self.times)
        step = max(1, int(round(seconds * self.fps)))
        return [(k0, min(n - 1, k0 + step)) for k0 in range(0, max(1, n - 1), step)]

    def animation_command(self, root="/bike", play=True, per_geometry=False) -> dict:
        """One ``set_animation`` with position/quaternion tracks per joint, the camera and the trace."""
        times = _f32(self.times)
        anims = []

        def clip(path, tracks):
            anims.append({"path": path, "clip": {"fps": 1.0, "name": "default", "tracks": tracks}})

        for name, (pos, quat) in self.poses(per_geometry).items():
            clip(f"{root}/{name}", [
                {"name": ".position", "type": "vector3", "times": times, "values": _f32(pos.ravel())},
                {"name": ".quaternion", "type": "quaternion", "times": times, "values": _f32(quat.ravel())},
            ])
        # camera follow: meshcat's orbit controls always aim at the world origin, so the scene
        # (bicycle, ground, trace) is shifted by minus the camera target instead
        shift = _f32(-self.camera_targets().ravel())
        for node in FOLLOW_NODES:
            clip(node, [{"name": ".position", "type": "vector3", "times": times, "values": shift}])
        end = float(self.times[-1])
        for i, (k0, _k1) in enumerate(self.trace_chunks):
            tk = float(self.times[k0])
            if tk <= 0.0:
                keys_t, keys_v = [0.0, max(end, 1e-3)], [True, True]
            else:
                keys_t, keys_v = [0.0, tk, max(end, tk + 1e-3)], [False, True, True]
            clip(f"/trace/c{i:04d}", [{"name": ".visible", "type": "bool", "times": keys_t, "values": keys_v}])
        return {"type": "set_animation", "path": "", "animations": anims,
                "options": {"play": bool(play), "repetitions": 1}}
