"""Per-frame meshes for other tools: one GLB (a scene of named, coloured meshes) or PLY (one
mesh with vertex colours) per frame, written through trimesh."""

from __future__ import annotations

import numpy as np
import trimesh

FORMATS = ("glb", "ply")


def frame_mesh_bytes(meshes: list[tuple[str, np.ndarray, np.ndarray, tuple]],
                     fmt: str) -> bytes:
    """meshes : (name, vertices (V, 3), faces (T, 3), sRGB colour uint8 (3,)) -> file bytes."""
    parts = []
    for name, vertices, faces, colour in meshes:
        rgba = np.append(np.asarray(colour, np.uint8), 255)
        mesh = trimesh.Trimesh(np.asarray(vertices, np.float64), np.asarray(faces, np.int64),
                               vertex_colors=np.tile(rgba, (len(vertices), 1)), process=False)
        parts.append((name, mesh))
    if fmt == "glb":
        scene = trimesh.Scene()
        for name, mesh in parts:
            scene.add_geometry(mesh, node_name=name, geom_name=name)
        return scene.export(file_type="glb")
    if fmt == "ply":
        merged = trimesh.util.concatenate([mesh for _, mesh in parts])
        return merged.export(file_type="ply")
    raise ValueError(f"mesh format {fmt!r}; expected one of {', '.join(FORMATS)}")
