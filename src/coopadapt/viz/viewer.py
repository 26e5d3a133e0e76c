"""The interactive viewer: a run in the browser with viser, a time slider and play/pause.

viser (a well-kept, typed Python library from the nerfstudio team) serves a three.js page
and streams scene updates over a websocket: meshes (the same coloured pieces the renderer
uses), frames, arrows, lines, and GUI controls whose callbacks run in Python. It was chosen
over meshcat (last release 2021) for its maintained releases, its GUI widgets (slider,
buttons, checkboxes) and its mesh upload from arrays.

The server binds 127.0.0.1 only (the page is for the person at this machine; an SSH tunnel
reaches it from elsewhere). The scene shows each robot's meshes (code-built robots as thick
lines), a disc in the robot's colour under its base, the load as its box or cylinder, the
actual (thick axes) and desired (thin axes) load frames, the desired path, and at each grasp
the internal force (magenta; the longest 0.15 m) and, when ticked, the force part of the
robot's whole wrench ``F_e`` (grey; the longest 0.25 m), each ending where it acts.
"""

from __future__ import annotations

import contextlib
import io
import socket
import threading
import time

import numpy as np

from coopadapt.viz.meshes import mesh_pieces
from coopadapt.viz.robot_geometry import LINK_RADIUS
from coopadapt.viz.scene import (
    DESIRED_COLOUR,
    FORCE_COLOUR,
    LOAD_COLOUR,
    RunScene,
    frame_samples,
)

__all__ = ["RunViewer", "free_port"]

_HOST = "127.0.0.1"


def free_port() -> int:
    """A TCP port that is free on 127.0.0.1 now."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind((_HOST, 0))
        return int(s.getsockname()[1])


def _rgb(colour) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in colour[:3])


def _wxyz(rotation: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    x, y, z, w = pin.Quaternion(rotation).coeffs()
    return np.array([w, x, y, z])


class RunViewer:
    """A viser server showing a :class:`RunScene`; :meth:`show` moves it to a sample.

    Parameters
    ----------
    scene : RunScene
        What to show.
    port : int or None
        The port on 127.0.0.1 (None: a free one).
    fps : float
        Frames per second of playback (also the slider's step).
    """

    def __init__(self, scene: RunScene, port: int | None = None, fps: float = 20.0):
        import viser

        self.scene = scene
        with contextlib.redirect_stdout(
            io.StringIO()
        ):  # viser prints a banner: the library doesn't
            self.server = viser.ViserServer(
                host=_HOST, port=free_port() if port is None else int(port), verbose=False
            )
        self.port = int(self.server.get_port())  # viser moves to the next port if it is taken
        self._index, self._times = frame_samples(scene.t, fps)
        self._fps = fps
        self._lock = threading.Lock()
        self._force_scale = scene.force_scale(0.15)
        self._build_scene()
        self._build_gui()
        self.show(0)

    @property
    def url(self) -> str:
        """The page's address."""
        return f"http://{_HOST}:{self.port}/"

    # -- scene ---------------------------------------------------------------------------------
    def _build_scene(self) -> None:
        scene, api = self.scene, self.server.scene
        api.set_up_direction("+y" if scene.planar else "+z")
        lo, hi = scene.bounds()
        centre, radius = 0.5 * (lo + hi), 0.5 * float(np.linalg.norm(hi - lo))
        camera = self.server.initial_camera
        camera.look_at = tuple(centre)
        if scene.planar:
            camera.position = tuple(centre + np.array([0.0, 0.0, 1.8 * radius]))
            camera.up = (0.0, 1.0, 0.0)
        else:
            heading = np.radians(self.scene.camera_heading())
            ahead = np.array([np.cos(heading), np.sin(heading), 0.5])
            camera.position = tuple(centre + 1.5 * radius * ahead / np.linalg.norm(ahead))
            camera.up = (0.0, 0.0, 1.0)
        self._robots = api.add_frame("/robots", show_axes=False)
        self._part_frames = []
        for i, (parts, colour) in enumerate(zip(scene.parts, scene.colours, strict=True)):
            name = scene.names[i]
            frames = []
            for j, part in enumerate(parts):
                node = f"/robots/{name}/part{j}"
                frames.append(api.add_frame(node, show_axes=False))
                self._add_part(f"{node}/shape", part)
            self._part_frames.append(frames)
            base = scene.robots[i].model.jointPlacements[1].translation.copy()
            if not scene.planar:
                base[2] = 0.0
                api.add_cylinder(
                    f"/robots/{name}/base_disc",
                    radius=0.14,
                    height=0.004,
                    color=_rgb(colour),
                    position=tuple(base),
                )
            api.add_label(f"/robots/{name}/label", name, position=tuple(base + [0, 0, 0.05]))
        self._links = [
            None
            if parts
            else api.add_line_segments(
                f"/robots/{scene.names[i]}/links",
                np.zeros((1, 2, 3)),
                _rgb(scene.colours[i]),
                thickness=2 * LINK_RADIUS,
            )
            for i, parts in enumerate(scene.parts)
        ]
        shape = scene.load
        if shape.kind == "box":
            self._load = api.add_box(
                "/load/actual/body", dimensions=tuple(2 * shape.size), color=_rgb(LOAD_COLOUR)
            )
        else:
            rotation = {0: (0.7071, 0.0, 0.7071, 0.0), 1: (0.7071, -0.7071, 0.0, 0.0)}
            self._load = api.add_cylinder(
                "/load/actual/body",
                radius=float(shape.size[0]),
                height=float(2 * shape.size[1]),
                color=_rgb(LOAD_COLOUR),
                wxyz=rotation.get(shape.axis, (1.0, 0.0, 0.0, 0.0)),
            )
        axes = max(0.08, 1.2 * shape.extent)
        self._actual = api.add_frame("/load/actual", axes_length=axes, axes_radius=0.006)
        self._desired = api.add_frame("/load/desired", axes_length=axes, axes_radius=0.003)
        path = scene.x_des[:, :3]
        step = max(1, len(path) // 200)
        points = path[::step]
        if len(points) > 1:
            segments = np.stack([points[:-1], points[1:]], axis=1)
            api.add_line_segments(
                "/load/desired_path", segments, _rgb(DESIRED_COLOUR), thickness=0.004
            )
        k = len(scene.robots)
        self._forces = api.add_arrows(
            "/wrenches/internal",
            np.zeros((k, 2, 3)),
            _rgb(FORCE_COLOUR),
            shaft_radius=0.006,
            head_radius=0.014,
            head_length=0.03,
        )
        self._wrenches = api.add_arrows(
            "/wrenches/whole",
            np.zeros((k, 2, 3)),
            (110, 110, 110),
            shaft_radius=0.005,
            head_radius=0.012,
            head_length=0.025,
        )
        self._whole_scale = scene.force_scale(0.25, whole=True)

    def _add_part(self, node: str, part) -> None:
        api = self.server.scene
        if part.kind == "mesh":
            for k, piece in enumerate(
                mesh_pieces(part.mesh_path, part.mesh_scale, part.rgba, part.own_colours)
            ):
                api.add_mesh_simple(
                    f"{node}{k}", piece.vertices, piece.faces, color=_rgb(piece.rgba), opacity=None
                )
        elif part.kind == "box":
            api.add_box(node, dimensions=tuple(2 * part.size), color=_rgb(part.rgba))
        elif part.kind in ("cylinder", "capsule"):
            api.add_cylinder(
                node,
                radius=float(part.size[0]),
                height=float(2 * part.size[1]),
                color=_rgb(part.rgba),
            )
        else:
            api.add_icosphere(node, radius=float(part.size[0]), color=_rgb(part.rgba))

    # -- controls ------------------------------------------------------------------------------
    def _build_gui(self) -> None:
        gui, scene = self.server.gui, self.scene
        gui.add_markdown(
            f"**{scene.title}**  \n"
            + ", ".join(f"{n} ({m})" for n, m in zip(scene.names, scene.models, strict=True))
        )
        self.slider = gui.add_slider(
            "time (s)",
            min=float(self._times[0]),
            max=float(self._times[-1]),
            step=1.0 / self._fps,
            initial_value=float(self._times[0]),
        )
        self.playing = gui.add_checkbox("play", initial_value=False)
        self.speed = gui.add_dropdown("speed", ("0.25x", "0.5x", "1x", "2x"), initial_value="1x")
        self.show_forces = gui.add_checkbox("internal forces", initial_value=True)
        self.show_wrenches = gui.add_checkbox("grasp forces F_e", initial_value=False)
        self.slider.on_update(lambda _: self.show(self._frame_at(self.slider.value)))
        for box in (self.show_forces, self.show_wrenches):
            box.on_update(lambda _: self.show(self._frame_at(self.slider.value)))

    def _frame_at(self, time_s: float) -> int:
        return int(
            np.clip(np.round((time_s - self._times[0]) * self._fps), 0, len(self._times) - 1)
        )

    # -- updates -------------------------------------------------------------------------------
    def show(self, frame: int) -> None:
        """Move every node to video frame ``frame`` (0 to ``len(times) - 1``)."""
        scene = self.scene
        k = int(self._index[frame])
        with self._lock, self.server.atomic():
            for i in range(len(scene.robots)):
                if scene.parts[i]:
                    for handle, placement in zip(
                        self._part_frames[i], scene.robot_placements(k, i), strict=True
                    ):
                        handle.position = placement.translation
                        handle.wxyz = _wxyz(placement.rotation)
                else:
                    points, _ = scene.robot_links(k, i)
                    self._links[i].points = np.stack([points[:-1], points[1:]], axis=1)
            for handle, desired in ((self._actual, False), (self._desired, True)):
                pose = scene.load_pose(k, desired)
                handle.position = pose.translation
                handle.wxyz = _wxyz(pose.rotation)
            grasps = scene.grasp_points(k)
            tails = grasps - self._force_scale * scene.internal_force[k]
            self._forces.points = np.stack([tails, grasps], axis=1)
            self._forces.visible = bool(self.show_forces.value)
            tails = grasps - self._whole_scale * scene.grasp_force[k]
            self._wrenches.points = np.stack([tails, grasps], axis=1)
            self._wrenches.visible = bool(self.show_wrenches.value)

    def set_robots_visible(self, visible: bool) -> None:
        """Show or hide every robot (the load, frames and paths stay)."""
        self._robots.visible = bool(visible)

    def play_forever(self) -> None:
        """Advance the slider while ``play`` is ticked, until interrupted (Ctrl-C)."""
        speeds = {"0.25x": 0.25, "0.5x": 0.5, "1x": 1.0, "2x": 2.0}
        last = time.perf_counter()
        while True:
            time.sleep(1.0 / self._fps)
            now = time.perf_counter()
            if self.playing.value:
                step = (now - last) * speeds[self.speed.value]
                value = self.slider.value + step
                if value > self._times[-1]:
                    value = float(self._times[0])
                self.slider.value = float(value)
            last = now

    def stop(self) -> None:
        """Stop the server (it closes its port)."""
        with contextlib.redirect_stdout(io.StringIO()):
            self.server.stop()
