"""Mesh files as coloured triangle sets, read with trimesh and cached on disk.

MuJoCo and the browser viewer take plain vertex and face arrays, not Collada (``.dae``)
files, so each mesh file is read once with trimesh (pycollada for ``.dae``), split into one
piece per colour (the file's own materials), simplified to at most about
``FACE_BUDGET`` triangles a file (fast-simplification's quadric decimation: the Panda's
visual meshes have 270 000 triangles, which cost Mesa's software renderer 0.3 s a frame,
while 10 times fewer look the same at video size), and stored as ``.npz`` in the cache folder
(``$COOPADAPT_CACHE_DIR``, else ``$XDG_CACHE_HOME/coopadapt``, else ``~/.cache/coopadapt``),
keyed by the file's path, size and modification time. A folder that cannot be written is
skipped silently: the meshes are then read again next time.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["MeshPiece", "mesh_pieces", "cache_dir", "FACE_BUDGET"]

_log = logging.getLogger("coopadapt.viz.meshes")
_CACHE_VERSION = 3
FACE_BUDGET = 3000  # triangles a mesh file, after simplification
_SMALL = 200  # pieces with fewer triangles are kept as they are


@dataclass(frozen=True)
class MeshPiece:
    """Triangles of one colour, in the mesh file's frame (scale applied).

    Attributes
    ----------
    vertices : numpy.ndarray
        (v, 3) float32, metres.
    faces : numpy.ndarray
        (f, 3) int32, indices into ``vertices``.
    rgba : numpy.ndarray
        (4,) colour in [0, 1].
    """

    vertices: np.ndarray
    faces: np.ndarray
    rgba: np.ndarray


def cache_dir() -> Path:
    """The folder where converted meshes are kept."""
    if os.environ.get("COOPADAPT_CACHE_DIR"):
        return Path(os.environ["COOPADAPT_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "coopadapt"


def _key(path: Path) -> str:
    stat = path.stat()
    text = f"{_CACHE_VERSION}|{path.resolve()}|{stat.st_size}|{stat.st_mtime_ns}"
    return hashlib.sha1(text.encode()).hexdigest()


def _read(path: Path) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    """Read a mesh file with trimesh: one (vertices, faces, rgba or None) per colour."""
    import trimesh

    scene = trimesh.load(str(path), force="scene")
    by_colour: dict[tuple, list] = {}
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        mesh = scene.geometry[name]
        if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
            continue
        mesh = trimesh.Trimesh(mesh.vertices, mesh.faces, process=True)  # welded: decimable
        vertices = trimesh.transform_points(mesh.vertices, transform)
        colour = None
        visual = scene.geometry[name].visual
        if visual.kind == "texture" and getattr(visual, "material", None) is not None:
            colour = tuple(np.asarray(visual.material.main_color, dtype=float) / 255.0)
        elif visual.kind in ("face", "vertex"):
            colour = tuple(np.asarray(visual.main_color, dtype=float) / 255.0)
        by_colour.setdefault(colour, []).append((vertices, np.asarray(mesh.faces)))
    merged = []
    for colour, parts in by_colour.items():
        offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
        vertices = np.concatenate([v for v, _ in parts]).astype(np.float32)
        faces = np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=True)])
        merged.append(
            (vertices, faces.astype(np.int32), None if colour is None else np.array(colour))
        )
    total = sum(len(f) for _, f, _ in merged)
    return [_simplified(v, f, FACE_BUDGET / max(total, 1), c) for v, f, c in merged]


def _simplified(vertices, faces, keep: float, colour):
    """The piece with about ``keep`` of its triangles (quadric decimation), if it is big."""
    if keep >= 1.0 or len(faces) <= _SMALL:
        return vertices, faces, colour
    import fast_simplification

    target = 1.0 - max(keep, _SMALL / len(faces))
    v, f = fast_simplification.simplify(vertices, faces, target_reduction=target)
    if len(f) == 0:
        return vertices, faces, colour
    return np.asarray(v, dtype=np.float32), np.asarray(f, dtype=np.int32), colour


def _load_cached(path: Path) -> list[tuple[np.ndarray, np.ndarray, np.ndarray | None]]:
    file = cache_dir() / "meshes" / f"{_key(path)}.npz"
    if file.is_file():
        try:
            with np.load(file) as z:
                count = int(z["count"])
                return [
                    (z[f"v{i}"], z[f"f{i}"], z[f"c{i}"] if z[f"c{i}"].size else None)
                    for i in range(count)
                ]
        except (OSError, ValueError, KeyError):
            pass  # a damaged cache entry: read the mesh again
    pieces = _read(path)
    arrays = {"count": np.array(len(pieces))}
    for i, (v, f, c) in enumerate(pieces):
        arrays[f"v{i}"], arrays[f"f{i}"] = v, f
        arrays[f"c{i}"] = np.zeros(0) if c is None else c
    try:
        file.parent.mkdir(parents=True, exist_ok=True)
        temporary = file.with_suffix(f".{os.getpid()}.tmp.npz")
        np.savez(temporary, **arrays)
        temporary.replace(file)
    except OSError as err:
        _log.debug("mesh cache not written (%s)", err)
    return pieces


@functools.lru_cache(maxsize=256)
def _pieces(path: str) -> tuple:
    return tuple(_load_cached(Path(path)))


def mesh_pieces(
    path: str | Path, scale: np.ndarray, colour: np.ndarray, own_colours: bool = True
) -> list[MeshPiece]:
    """The coloured pieces of a mesh file, scaled by ``scale`` (3,).

    ``own_colours`` keeps the file's materials where it has them; otherwise (or where a
    piece has none) every piece takes ``colour`` (rgba), e.g. the URDF's material.
    """
    scale = np.asarray(scale, dtype=np.float32)
    colour = np.asarray(colour, dtype=float)
    out = []
    for vertices, faces, rgba in _pieces(str(Path(path).resolve())):
        chosen = rgba if own_colours and rgba is not None else colour
        out.append(MeshPiece(vertices * scale, faces, np.asarray(chosen, dtype=float)))
    return out
