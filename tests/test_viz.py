"""Drawing runs: robot geometry against Pinocchio, frame timing, rendered pixels, videos."""

from __future__ import annotations

import functools
import logging
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from PIL import Image

import coopadapt as ca
from coopadapt.scenario import build, load_scenario
from coopadapt.viz.robot_geometry import (
    _package_dirs,
    link_segments,
    part_placements,
    urdf_parts,
)
from coopadapt.viz.scene import ROBOT_COLOURS, RunScene, frame_samples

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "scenarios"


def _scenario(name: str, duration: float):
    data = load_scenario(SCENARIOS / f"{name}.toml").resolved()
    data["simulation"]["duration"] = duration
    data["outputs"] = {"report": False, "animate": False}
    return load_scenario(data)


@pytest.fixture(scope="module")
def planar_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("planar") / "run"
    ca.simulate(_scenario("planar_4r", 0.1), out)
    return out


@pytest.fixture(scope="module")
def pandas_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("pandas") / "run"
    ca.simulate(_scenario("default", 0.04), out)
    return out


@pytest.mark.parametrize("fps", [5.0, 20.0, 24.0], ids=lambda f: f"{f:g}fps")
@pytest.mark.parametrize("duration", [0.5, 3.0, 10.0], ids=lambda d: f"{d:g}s")
def test_frame_count_follows_duration_and_rate(duration, fps):
    t = np.arange(int(round(duration / 0.002)) + 1) * 0.002
    index, times = frame_samples(t, fps)
    assert len(index) == int(np.floor(duration * fps + 1e-9)) + 1  # not a fixed 60
    assert np.allclose(np.diff(times), 1.0 / fps)
    assert np.all(np.abs(t[index] - times) <= 0.001 + 1e-12)  # the nearest sample


@functools.cache
def _full_visual(path: str):
    """The unreduced URDF model and its visual geometry (Baxter's takes 2 s: loaded once)."""
    return pin.buildModelsFromUrdf(
        path, package_dirs=_package_dirs(Path(path)), geometry_types=pin.GeometryType.VISUAL
    )


def _full_geometry_placements(spec, q: np.ndarray) -> dict[str, pin.SE3]:
    """Every visual part of the unreduced URDF, placed by Pinocchio, base from the spec."""
    robot = ca.load_robot(spec.model)
    full, geometry = _full_visual(str(robot.source.path))
    q_full = pin.neutral(full)
    locked = dict(robot.source.locked_joints)
    for j in range(1, full.njoints):
        name = full.names[j]
        value = locked[name] if name in locked else q[robot.joint_names.index(name)]
        q_full[full.idx_qs[j]] = value
    data, geometry_data = full.createData(), geometry.createData()
    pin.forwardKinematics(full, data, q_full)
    pin.updateGeometryPlacements(full, data, geometry, geometry_data)
    base = spec.base.se3()
    return {g.name: base * geometry_data.oMg[i] for i, g in enumerate(geometry.geometryObjects)}


def test_urdf_parts_sit_where_pinocchio_puts_the_unreduced_robot():
    # Independent computation: the full URDF model (locked joints at their values), Pinocchio's
    # own geometry placements, the base from the scenario text; a Panda, an xArm7 and a Baxter
    # arm (other arm locked). Agreement is at round-off (measured < 1e-15 m); a missing base,
    # a wrong joint map or a lost locked joint moves parts by centimetres.
    scen = load_scenario(SCENARIOS / "three_arms_plate.toml")
    built = build(scen)
    robots = list(built.system.robots)
    parts = urdf_parts(robots)
    q = built.initial_state.q
    for robot, robot_parts, spec, s in zip(
        robots, parts, scen.robots, built.system.slices, strict=True
    ):
        data = robot.create_data()
        pin.forwardKinematics(robot.model, data, q[s])
        expected = _full_geometry_placements(spec, q[s])
        names = [p.name for p in robot_parts]
        assert set(names) <= set(expected)
        assert any("link0" in n or "base" in n for n in names) or spec.model.startswith("baxter")
        for part, placement in zip(
            robot_parts, part_placements(robot, robot_parts, data), strict=True
        ):
            reference = expected[part.name]
            assert np.allclose(placement.translation, reference.translation, atol=1e-9), part.name
            assert np.allclose(placement.rotation, reference.rotation, atol=1e-9), part.name


def test_baxter_arms_share_one_torso_each_part_drawn_once():
    built = build(load_scenario(SCENARIOS / "baxter_box.toml"))
    parts = urdf_parts(list(built.system.robots))
    names = [p.name for robot_parts in parts for p in robot_parts]
    assert len(names) == len(set(names))  # no part drawn twice
    _, geometry = _full_visual(str(built.system.robots[0].source.path))
    assert set(names) == {g.name for g in geometry.geometryObjects}  # and none lost
    left, right = ({p.name for p in robot_parts} for robot_parts in parts)
    assert "torso_0" in left and "left_upper_shoulder_0" in left
    assert "right_upper_shoulder_0" in right and "torso_0" not in right


def test_planar_links_are_the_link_lengths_and_ppp_segments_the_joint_travels():
    planar = ca.load_robot("planar", lengths=[0.5, 0.4, 0.3, 0.2])
    q = np.array([0.3, -0.7, 1.1, -0.2])
    points, prismatic = link_segments(planar, planar.create_data(), q)
    assert np.allclose(np.linalg.norm(np.diff(points, axis=0), axis=1), [0.5, 0.4, 0.3, 0.2])
    angles = np.cumsum(q)  # independent: planar forward kinematics by hand
    tip = np.array(
        [
            np.sum([0.5, 0.4, 0.3, 0.2] * np.cos(angles)),
            np.sum([0.5, 0.4, 0.3, 0.2] * np.sin(angles)),
        ]
    )
    assert np.allclose(points[-1, :2], tip)
    assert not prismatic.any()
    ppp = ca.load_robot("ppp")
    q = np.array([0.2, -0.15, 0.3])
    points, prismatic = link_segments(ppp, ppp.create_data(), q)
    axes = np.array([[1, 0, 0], [0, 1, 0], [np.sqrt(0.5), np.sqrt(0.5), 0]])
    assert np.allclose(np.diff(points, axis=0), q[:, None] * axes)
    assert prismatic.all()


def _renderer_or_skip(scene, width, height):
    from coopadapt.viz.render import RenderUnavailable, open_renderer

    try:
        return open_renderer(scene, width, height)
    except RenderUnavailable as err:
        pytest.skip(f"no offscreen OpenGL here: {err}")


def _colour_mask(image: np.ndarray, colour) -> np.ndarray:
    target = np.array(colour) * 255
    return np.linalg.norm(image.astype(float) - target, axis=2) < 60.0


def test_planar_render_draws_each_arm_on_its_own_side(planar_run):
    scene = RunScene.from_folder(planar_run)
    renderer = _renderer_or_skip(scene, 240, 180)
    try:
        image = renderer.frame(0)
    finally:
        renderer.close()
    half = image.shape[1] // 2
    left, right = _colour_mask(image, ROBOT_COLOURS[0]), _colour_mask(image, ROBOT_COLOURS[1])
    # measured: about 300 pixels per arm on its side at 240 x 180, 0 on the other side
    assert left[:, :half].sum() > 150 and left[:, half:].sum() < 20
    assert right[:, half:].sum() > 150 and right[:, :half].sum() < 20


def test_panda_meshes_cover_the_picture_where_the_robots_stand(pandas_run):
    scene = RunScene.from_folder(pandas_run)
    renderer = _renderer_or_skip(scene, 240, 180)
    try:
        with_robots = renderer.frame(0)
        robot_geoms = renderer.model.geom_bodyid > 0
        robot_geoms &= renderer.model.geom_bodyid != renderer.model.body("load").id
        renderer.model.geom_rgba[robot_geoms, 3] = 0.0
        without = renderer.frame(0)
    finally:
        renderer.close()
    changed = np.abs(with_robots.astype(int) - without.astype(int)).sum(axis=2) > 30
    columns = np.flatnonzero(changed.any(axis=0))
    # measured: the two Pandas change 10 % of the pixels, spread over 60 % of the width
    assert changed.mean() > 0.04
    assert columns.max() - columns.min() > 0.4 * changed.shape[1]


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_animation_file_has_the_frames_asked_for(planar_run, tmp_path, fmt):
    from coopadapt.viz import write_animation

    scene = RunScene.from_folder(planar_run)
    info = write_animation(scene, tmp_path / f"a.{fmt}", fps=20.0, size=(160, 120))
    expected = int(np.floor((scene.t[-1] - scene.t[0]) * 20.0 + 1e-9)) + 1
    assert info.frames == expected
    if fmt == "gif":
        with Image.open(info.path) as gif:
            assert gif.n_frames == expected and gif.size == (160, 120)
    else:
        import imageio_ffmpeg

        reader = imageio_ffmpeg.read_frames(str(info.path))
        meta = next(reader)
        assert tuple(meta["size"]) == (160, 120)
        assert sum(1 for _ in reader) == expected


def test_without_opengl_a_labelled_drawing_and_one_notice(
    planar_run, tmp_path, monkeypatch, caplog
):
    from coopadapt.viz import write_animation

    monkeypatch.setenv("MUJOCO_GL", "osmesa")  # Debian's base image has no libOSMesa
    scene = RunScene.from_folder(planar_run)
    with caplog.at_level(logging.INFO, logger="coopadapt"):
        info = write_animation(scene, tmp_path / "a.gif", fps=10.0, size=(200, 150))
    if info.renderer == "osmesa":
        pytest.skip("OSMesa renders on this machine: no fallback to see")
    assert info.renderer == "matplotlib"
    notices = [r for r in caplog.records if "simplified" in r.getMessage()]
    assert len(notices) == 1 and "\n" not in notices[0].getMessage()


def test_render_command_writes_the_gif_of_a_results_folder(planar_run):
    from click.testing import CliRunner

    from coopadapt.cli import cli

    result = CliRunner().invoke(
        cli, ["render", str(planar_run), "--format", "gif", "--fps", "10", "--size", "160x120"]
    )
    assert result.exit_code == 0, result.output
    with Image.open(planar_run / "animation.gif") as gif:
        assert gif.n_frames == 2  # 0.1 s at 10 frames/s: t = 0 and 0.1 s


def test_render_of_a_folder_without_a_run_names_what_is_missing(tmp_path):
    from coopadapt.errors import CoopAdaptError
    from coopadapt.report import render_folder

    with pytest.raises(CoopAdaptError, match="scenario.toml"):
        render_folder(tmp_path)
