"""What a mesh holds: counts, face degrees, bounding box, names, topology.

    info(mesh) -> dict   the object `meshtool info --json` prints (without "path"):
      positions, texcoords, normals, faces, corners, lines, points      int counts
      face_degrees      {"3": n, "4": n, ...}  faces by number of corners
      corner_attributes {"texcoord": n, "normal": n}  corners that carry each attribute
      bbox              [[xmin, ymin, zmin], [xmax, ymax, zmax]] of all positions (null if none)
      objects, groups, materials, mtllibs   name lists
      smoothing_groups  sorted distinct smoothing group numbers used by faces (0 = off)
      position_w, vertex_colors   whether the file had 'v x y z w' / 'v x y z r g b'
      topology          see meshtool.ops.topology.topology_report
"""

from __future__ import annotations

import numpy as np

from ..core.topology import topology_report
from ..mesh import Mesh


def info(mesh: Mesh) -> dict:
    # counted, not sorted: np.unique of (F,) degrees sorted a copy (2x the CSR offsets again)
    counts = np.bincount(mesh.face_degrees())
    degrees = np.flatnonzero(counts)
    counts = counts[degrees]
    if len(mesh.positions):
        bbox = [mesh.positions.min(axis=0).tolist(), mesh.positions.max(axis=0).tolist()]
    else:
        bbox = None
    return {
        "positions": len(mesh.positions),
        "texcoords": len(mesh.texcoords),
        "normals": len(mesh.normals),
        "faces": mesh.n_faces,
        "corners": mesh.n_corners,
        "lines": mesh.n_lines,
        "points": mesh.n_points,
        "face_degrees": {str(int(d)): int(c) for d, c in zip(degrees, counts, strict=True)},
        "corner_attributes": {
            "texcoord": int(np.count_nonzero(mesh.corner_texcoord >= 0)),
            "normal": int(np.count_nonzero(mesh.corner_normal >= 0)),
        },
        "bbox": bbox,
        "objects": list(mesh.object_names),
        "groups": list(mesh.group_names),
        "materials": list(mesh.material_names),
        "mtllibs": list(mesh.mtllibs),
        "smoothing_groups": sorted(int(s) for s in np.unique(mesh.face_smoothing)),
        "position_w": mesh.position_w is not None,
        "vertex_colors": mesh.colors is not None,
        "topology": topology_report(mesh),
    }
