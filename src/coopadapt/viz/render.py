"""Offscreen rendering of a run with MuJoCo: the robots' meshes, the load, paths and forces.

MuJoCo's renderer (``mujoco`` on PyPI, the project's physics oracle too) draws with
OpenGL without a window: EGL (Mesa's software rasteriser on a machine without a GPU) or
OSMesa. The scene is a MuJoCo model with one mocap body per robot part and one for the
load; each frame sets their poses from Pinocchio's kinematics (the same model the run used)
and adds the paths, the links of code-built robots and the force arrows as scene geoms.

:func:`open_renderer` tries ``$MUJOCO_GL`` if set, else EGL then OSMesa, and raises
:class:`RenderUnavailable` when none works (the caller then draws the simpler fallback).
"""

from __future__ import annotations

import ctypes.util
import os

import numpy as np
import pinocchio as pin

from coopadapt.errors import CoopAdaptError
from coopadapt.viz.meshes import mesh_pieces
from coopadapt.viz.robot_geometry import LINK_RADIUS
from coopadapt.viz.scene import (
    ACTUAL_COLOUR,
    DESIRED_COLOUR,
    FORCE_COLOUR,
    LOAD_COLOUR,
    RunScene,
)

__all__ = ["MujocoRenderer", "RenderUnavailable", "open_renderer"]

_PATH_POINTS = 100  # segments of the drawn desired and actual paths
_FOVY = 40.0  # degrees


class RenderUnavailable(CoopAdaptError):
    """No OpenGL context could be made for offscreen rendering."""


def _context(width: int, height: int):
    """An OpenGL context from the first backend that works: ($MUJOCO_GL), EGL, OSMesa."""
    wanted = os.environ.get("MUJOCO_GL", "").lower()
    order = [wanted] if wanted in ("egl", "osmesa", "glfw") else ["egl", "osmesa"]
    reasons = []
    for backend in order:
        library = {"egl": "EGL", "osmesa": "OSMesa"}.get(backend)
        if library and ctypes.util.find_library(library) is None:
            reasons.append(f"{backend}: lib{library} is not installed")
            continue  # a context made without its library fails noisily on deletion
        try:
            if backend == "egl":
                from mujoco.egl import GLContext
            elif backend == "osmesa":
                from mujoco.osmesa import GLContext
            else:
                from mujoco.glfw import GLContext
            context = GLContext(width, height)
            context.make_current()
            return context, backend
        except Exception as err:  # noqa: BLE001 - any failure means: try the next backend
            reasons.append(f"{backend}: {type(err).__name__}: {err}".splitlines()[0])
    raise RenderUnavailable("no OpenGL for offscreen rendering (" + "; ".join(reasons) + ")")


def _rgba(colour, alpha: float = 1.0) -> list[float]:
    c = list(colour)
    return c[:3] + [c[3] if len(c) > 3 else alpha]


def _quat_wxyz(rotation: np.ndarray) -> np.ndarray:
    x, y, z, w = pin.Quaternion(rotation).coeffs()
    return np.array([w, x, y, z])


class MujocoRenderer:
    """Draws frames of a :class:`RunScene`; make one with :func:`open_renderer`."""

    def __init__(self, scene: RunScene, width: int, height: int, forces: bool = False):
        import mujoco

        self.mj = mujoco
        self.scene = scene
        self.width, self.height = width, height
        self.forces = forces
        self._context, self.backend = _context(width, height)
        self.model = self._compile()
        self.data = mujoco.MjData(self.model)
        self._mjr = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._mjr)
        self._scn = mujoco.MjvScene(self.model, maxgeom=20000)
        self._option = mujoco.MjvOption()
        self._camera = self._place_camera()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.zeros((height, width, 3), dtype=np.uint8)
        step = max(1, len(scene.t) // _PATH_POINTS)
        self._path_index = np.arange(0, len(scene.t), step)
        self._force_scale = scene.force_scale(0.15)

    # -- the model: one mocap body per part --------------------------------------------------
    def _compile(self):
        mj, scene = self.mj, self.scene
        spec = mj.MjSpec()
        spec.visual.global_.offwidth = self.width
        spec.visual.global_.offheight = self.height
        spec.visual.quality.offsamples = 0  # 4x MSAA costs Mesa 5x the time
        spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
        spec.visual.headlight.diffuse = [0.55, 0.55, 0.55]
        spec.visual.headlight.specular = [0.1, 0.1, 0.1]
        spec.visual.rgba.haze = [0.97, 0.97, 0.97, 1.0]
        lo, hi = scene.bounds()
        self._bounds = (lo, hi)
        world = spec.worldbody
        light = world.add_light()
        light.pos = [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), hi[2] + 2.0]
        light.dir = [0.0, 0.0, -1.0]
        light.diffuse = [0.5, 0.5, 0.5]
        light.castshadow = False
        sky = spec.add_texture(
            name="sky",
            type=mj.mjtTexture.mjTEXTURE_SKYBOX,
            builtin=mj.mjtBuiltin.mjBUILTIN_GRADIENT,
        )
        sky.rgb1, sky.rgb2 = [1.0, 1.0, 1.0], [0.80, 0.86, 0.92]
        sky.width = sky.height = 256
        texture = spec.add_texture(
            name="grid", type=mj.mjtTexture.mjTEXTURE_2D, builtin=mj.mjtBuiltin.mjBUILTIN_CHECKER
        )
        texture.rgb1, texture.rgb2 = [0.92, 0.92, 0.92], [0.84, 0.84, 0.86]
        texture.width = texture.height = 256
        material = spec.add_material(name="grid")
        material.textures[mj.mjtTextureRole.mjTEXROLE_RGB] = "grid"
        material.texrepeat = [8, 8]
        material.texuniform = True
        floor = world.add_geom()
        floor.type = mj.mjtGeom.mjGEOM_PLANE
        floor.material = "grid"
        floor.size = [0.0, 0.0, 0.05]
        self._lowest = self._lowest_points()
        self._floor_z = -0.06 if scene.planar else self._floor_height(lo[2])
        floor.pos = [0.0, 0.0, self._floor_z]
        floor.contype = floor.conaffinity = 0
        self._bodies = []  # (robot index, part index) per mocap body
        count = 0
        for i, parts in enumerate(scene.parts):
            for j, part in enumerate(parts):
                body = world.add_body(name=f"r{i}p{j}", mocap=True)
                self._add_part_geoms(spec, body, part, f"r{i}p{j}")
                self._bodies.append((i, j))
                count += 1
        load = world.add_body(name="load", mocap=True)  # see-through in a plane: links inside
        self._add_load_geom(load, LOAD_COLOUR + ((0.7,) if scene.planar else (1.0,)))
        self._load_body = count
        return spec.compile()

    def _lowest_points(self) -> list[float | None]:
        """Each robot's lowest mesh point (m) at the first sample; None without meshes."""
        scene, out = self.scene, []
        for i, parts in enumerate(scene.parts):
            lowest = []
            for part, placement in zip(parts, scene.robot_placements(0, i), strict=True):
                if part.kind != "mesh":
                    continue
                for piece in mesh_pieces(part.mesh_path, part.mesh_scale, part.rgba):
                    z = placement.rotation[2] @ piece.vertices.T + placement.translation[2]
                    lowest.append(float(z.min()))
            out.append(min(lowest) if lowest else None)
        return out

    def _floor_height(self, default: float) -> float:
        """The floor: under the highest-standing robot (a Baxter pedestal may go through it)."""
        known = [z for z in self._lowest if z is not None]
        return max(known) if known else float(default)

    def _add_part_geoms(self, spec, body, part, prefix: str):
        mj = self.mj
        if part.kind == "mesh":
            for k, piece in enumerate(
                mesh_pieces(part.mesh_path, part.mesh_scale, part.rgba, part.own_colours)
            ):
                mesh = spec.add_mesh(name=f"{prefix}m{k}")
                mesh.uservert = piece.vertices.reshape(-1).astype(float).tolist()
                mesh.userface = piece.faces.reshape(-1).tolist()
                mesh.inertia = mj.mjtMeshInertia.mjMESH_INERTIA_SHELL
                geom = body.add_geom(type=mj.mjtGeom.mjGEOM_MESH, meshname=mesh.name)
                geom.rgba = _rgba(piece.rgba)
                geom.contype = geom.conaffinity = 0
            return
        kinds = {
            "box": mj.mjtGeom.mjGEOM_BOX,
            "cylinder": mj.mjtGeom.mjGEOM_CYLINDER,
            "sphere": mj.mjtGeom.mjGEOM_SPHERE,
            "capsule": mj.mjtGeom.mjGEOM_CAPSULE,
        }
        geom = body.add_geom(type=kinds[part.kind])
        geom.size = list(part.size) + [0.0] * (3 - len(part.size))
        geom.rgba = _rgba(part.rgba)
        geom.contype = geom.conaffinity = 0

    def _add_load_geom(self, body, rgba):
        mj, shape = self.mj, self.scene.load
        geom = body.add_geom()
        geom.contype = geom.conaffinity = 0
        geom.rgba = list(rgba)
        if shape.kind == "box":
            geom.type = mj.mjtGeom.mjGEOM_BOX
            geom.size = list(shape.size)
        else:
            geom.type = mj.mjtGeom.mjGEOM_CYLINDER
            geom.size = [shape.size[0], shape.size[1], 0.0]
            if shape.axis == 0:
                geom.quat = [np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0]
            elif shape.axis == 1:
                geom.quat = [np.sqrt(0.5), -np.sqrt(0.5), 0.0, 0.0]

    # -- camera ------------------------------------------------------------------------------
    def _place_camera(self):
        mj, scene = self.mj, self.scene
        lo, hi = self._bounds
        centre = 0.5 * (lo + hi)
        camera = mj.MjvCamera()
        camera.type = mj.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = centre
        aspect = self.width / self.height
        tan = np.tan(np.radians(_FOVY / 2.0))
        if scene.planar:  # look down -z, +y up on the screen
            camera.azimuth, camera.elevation = 90.0, -90.0
            half_w, half_h = 0.5 * (hi[0] - lo[0]), 0.5 * (hi[1] - lo[1])
            camera.distance = 1.08 * max(half_h, half_w / aspect) / tan + 0.1
            return camera
        camera.azimuth = scene.camera_heading() + 180.0  # MuJoCo's azimuth: where it looks
        camera.elevation = -25.0
        radius = 0.5 * np.linalg.norm(hi - lo)
        camera.distance = 0.78 * radius / tan
        return camera

    # -- one frame ---------------------------------------------------------------------------
    def _set_poses(self, k: int):
        scene = self.scene
        for i in range(len(scene.robots)):
            if not scene.parts[i]:
                continue
            placements = scene.robot_placements(k, i)
            for body, (owner, j) in enumerate(self._bodies):
                if owner == i:
                    self.data.mocap_pos[body] = placements[j].translation
                    self.data.mocap_quat[body] = _quat_wxyz(placements[j].rotation)
        load = scene.load_pose(k)
        self.data.mocap_pos[self._load_body] = load.translation
        self.data.mocap_quat[self._load_body] = _quat_wxyz(load.rotation)
        self.mj.mj_kinematics(self.model, self.data)

    def _add_geom(self, kind, size, pos, rotation, rgba) -> None:
        scn = self._scn
        if scn.ngeom >= scn.maxgeom:
            return
        geom = scn.geoms[scn.ngeom]
        self.mj.mjv_initGeom(
            geom,
            kind,
            np.asarray(size, dtype=float),
            np.asarray(pos, dtype=float),
            np.asarray(rotation, dtype=float).reshape(9),
            np.asarray(rgba, dtype=np.float32),
        )
        scn.ngeom += 1

    def _add_connector(self, kind, width, start, end, rgba) -> None:
        if np.linalg.norm(np.asarray(end) - np.asarray(start)) < 1e-6:
            return
        scn = self._scn
        if scn.ngeom >= scn.maxgeom:
            return
        self._add_geom(kind, np.zeros(3), np.zeros(3), np.eye(3), rgba)
        self.mj.mjv_connector(
            scn.geoms[scn.ngeom - 1],
            kind,
            width,
            np.asarray(start, dtype=float),
            np.asarray(end, dtype=float),
        )

    def _decorate(self, k: int):
        """The scene geoms of sample k: paths, base discs or links, grasps, forces."""
        self._draw_paths(k)
        for i, colour in enumerate(self.scene.colours):
            if self.scene.parts[i]:
                self._draw_base_disc(i, colour)
            else:
                self._draw_links(k, i, colour)
        self._draw_grasps(k)

    def _draw_paths(self, k: int):
        """The desired path (whole run) and the actual one so far, as lines (pixels wide).

        Capsules would cost the software rasteriser about 0.5 ms each.
        """
        line, width = self.mj.mjtGeom.mjGEOM_LINE, max(2.0, self.height / 160)
        path = self._path_index
        desired, actual = self.scene.x_des[path, :3], self.scene.x[path[path <= k], :3]
        for a, b in zip(desired[:-1], desired[1:], strict=True):
            self._add_connector(line, width, a, b, DESIRED_COLOUR + (1.0,))
        for a, b in zip(actual[:-1], actual[1:], strict=True):
            self._add_connector(line, 0.6 * width, a, b, ACTUAL_COLOUR + (1.0,))

    def _draw_base_disc(self, i: int, colour):
        """A disc in the robot's colour on the floor under its first joint."""
        base = self.scene.robots[i].model.jointPlacements[1].translation.copy()
        base[2] = max(self._floor_z, self._lowest[i] or self._floor_z) + 0.002
        self._add_geom(
            self.mj.mjtGeom.mjGEOM_CYLINDER, [0.14, 0.002, 0.0], base, np.eye(3), colour + (1.0,)
        )

    def _draw_links(self, k: int, i: int, colour):
        """A code-built robot: capsule links, flat bars for prismatic joints, joints, base."""
        mj = self.mj
        points, prismatic = self.scene.robot_links(k, i)
        for a, b, slides in zip(points[:-1], points[1:], prismatic, strict=True):
            if slides:
                self._add_slider(a, b, colour)
            else:
                self._add_connector(mj.mjtGeom.mjGEOM_CAPSULE, LINK_RADIUS, a, b, colour + (1.0,))
        joint_colour = tuple(0.55 * np.array(colour)) + (1.0,)
        for p in points[:-1]:
            self._add_geom(
                mj.mjtGeom.mjGEOM_SPHERE, [1.25 * LINK_RADIUS] * 3, p, np.eye(3), joint_colour
            )
        block = [2.2 * LINK_RADIUS, 1.2 * LINK_RADIUS, LINK_RADIUS]
        self._add_geom(
            mj.mjtGeom.mjGEOM_BOX,
            block,
            points[0] - [0, block[1], 0],
            np.eye(3),
            (0.3, 0.3, 0.3, 1.0),
        )

    def _draw_grasps(self, k: int):
        """A sphere in each robot's colour at its grasp; with forces, the internal force."""
        mj, scene = self.mj, self.scene
        for i, (p, colour) in enumerate(zip(scene.grasp_points(k), scene.colours, strict=True)):
            self._add_geom(mj.mjtGeom.mjGEOM_SPHERE, [0.018] * 3, p, np.eye(3), colour + (1.0,))
            if self.forces and self._force_scale > 0.0:  # the arrow ends where it acts
                if scene.planar:  # in front of the links, which lie along the force
                    p = p + np.array([0.0, 0.0, 2.0 * LINK_RADIUS])
                tail = p - self._force_scale * scene.internal_force[k, i]
                self._add_connector(mj.mjtGeom.mjGEOM_ARROW, 0.012, tail, p, FORCE_COLOUR + (1.0,))

    def _add_slider(self, start, end, colour):
        """A prismatic joint's travel: a flat bar from its fixed side to its carriage."""
        mj = self.mj
        axis = np.asarray(end) - np.asarray(start)
        length = np.linalg.norm(axis)
        if length < 1e-6:
            return
        x = axis / length
        z = np.array([0.0, 0.0, 1.0])
        y = np.cross(z, x)
        rotation = np.column_stack([x, y, z])
        centre = 0.5 * (np.asarray(start) + np.asarray(end))
        self._add_geom(
            mj.mjtGeom.mjGEOM_BOX,
            [0.5 * length, 0.8 * LINK_RADIUS, 0.8 * LINK_RADIUS],
            centre,
            rotation,
            colour + (1.0,),
        )

    def frame(self, k: int) -> np.ndarray:
        """The picture of sample k, (height, width, 3) uint8."""
        mj = self.mj
        self._context.make_current()
        self._set_poses(k)
        mj.mjv_updateScene(
            self.model,
            self.data,
            self._option,
            None,
            self._camera,
            mj.mjtCatBit.mjCAT_ALL,
            self._scn,
        )
        self._decorate(k)
        mj.mjr_render(self._rect, self._scn, self._mjr)
        mj.mjr_readPixels(self._pixels, None, self._rect, self._mjr)
        return np.flipud(self._pixels).copy()

    def close(self) -> None:
        """Free the OpenGL resources."""
        if self._mjr is not None:
            self._mjr.free()
            self._mjr = None
        if self._context is not None:
            self._context.free()
            self._context = None


def open_renderer(scene: RunScene, width: int, height: int, forces: bool = False):
    """A :class:`MujocoRenderer`, or :class:`RenderUnavailable` when no backend works."""
    try:
        import mujoco  # noqa: F401
    except ImportError as err:
        raise RenderUnavailable(f"MuJoCo is not installed ({err})") from err
    return MujocoRenderer(scene, width, height, forces)
