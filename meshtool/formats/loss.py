"""What a format cannot hold of a mesh: the list the CLI prints ("STL: dropped 2930 texcoords, ...").

    losses(mesh, name) -> list[str]   e.g. ["2930 texcoords", "4 groups", "1 material",
                                            "6 polygons triangulated"]; [] when nothing is lost

What each format keeps (everything else present in the mesh is listed):
    glb/gltf   positions, texcoords (u, v), normals, vertex colours, objects, groups, materials
               (triangles only: polygons are triangulated)
    ply        positions, texcoords (u, v), normals, vertex colours, polygons
    stl        positions (float32), triangles (a facet normal is computed, vertex normals dropped)
    off        positions, polygons
    obj        everything but the material definitions a glTF holds itself (Mesh.materials): an
               OBJ keeps those in MTL and image files, which `meshtool package` writes
Never kept beside OBJ: lines, points, smoothing groups, the 'v' w component, a texcoord's w.
glb/gltf keep only objects and groups with faces ("1 empty object"). Positions no face uses are
dropped where the writer takes only the faces' vertices (unused_positions: the CLI lists them).
"""

from __future__ import annotations

import numpy as np

KEEPS = {
    "glb": {"texcoords", "normals", "colors", "objects", "groups", "materials"},
    "gltf": {"texcoords", "normals", "colors", "objects", "groups", "materials"},
    "ply": {"texcoords", "normals", "colors", "polygons"},
    "ply-ascii": {"texcoords", "normals", "colors", "polygons"},
    "ply-double": {"texcoords", "normals", "colors", "polygons"},
    "stl": set(),
    "stl-ascii": set(),
    "off": {"polygons"},
}


def _plural(n: int, word: str) -> str:
    return f"{n} {word}" if n == 1 else f"{n} {word}s"


def _used_names(index: np.ndarray) -> int:
    """How many distinct names (>= 0) `index` uses."""
    if not len(index) or index.max() < 0:
        return 0
    if index.min() == index.max():
        return 1
    return int(np.count_nonzero(np.bincount(index[index >= 0])))


def _any(index: np.ndarray) -> bool:
    """Any entry >= 0 (a corner with a texcoord, ...)."""
    return bool(len(index)) and index.max() >= 0


def unused_positions(mesh) -> int:
    """How many positions no face corner uses (a format that writes only faces' vertices drops them)."""
    if not len(mesh.positions):
        return 0
    used = np.zeros(len(mesh.positions), bool)
    used[mesh.corner_position] = True
    return int(len(used) - np.count_nonzero(used))


def losses(mesh, name: str) -> list[str]:
    """The parts of `mesh` that format `name` drops, counted (see the module docstring)."""
    if name == "obj":
        return _obj_losses(mesh)
    keeps = KEEPS[name]
    out = []
    shared = mesh.corner_texcoord is mesh.corner_position and mesh.n_corners > 0   # every corner has one
    has_t = shared or _any(mesh.corner_texcoord)
    if has_t and "texcoords" not in keeps:
        out.append(_plural(len(mesh.texcoords), "texcoord"))
    elif has_t and mesh.texcoords.shape[1] > 2 and (mesh.texcoords[:, 2:] != 0).any():
        out.append(_plural(len(mesh.texcoords), "texcoord w component"))
    if "normals" not in keeps and ((mesh.corner_normal is mesh.corner_position and mesh.n_corners > 0)
                                   or _any(mesh.corner_normal)):
        out.append(_plural(len(mesh.normals), "normal"))
    if mesh.colors is not None and "colors" not in keeps:
        out.append(_plural(len(mesh.colors), "vertex colour"))
    if mesh.position_w is not None and (mesh.position_w != 1).any():
        out.append(_plural(int((mesh.position_w != 1).sum()), "position w"))
    for kind, word in (("objects", "object"), ("groups", "group"), ("materials", "material")):
        # no names: every face's index is -1 (Mesh.validate), nothing to read
        if kind not in keeps and getattr(mesh, word + "_names"):
            n = _used_names(getattr(mesh, "face_" + word))
            if n:
                out.append(_plural(n, word))
    for kind, word in (("objects", "object"), ("groups", "group")):
        names = getattr(mesh, word + "_names")
        # a format that keeps them keeps only those with faces (a glTF node or primitive per name)
        if kind in keeps and names:
            n = len(names) - _used_names(getattr(mesh, "face_" + word))
            if n:
                out.append(_plural(n, f"empty {word}"))
    s = mesh.face_smoothing
    if len(s) and s.any():   # one pass (min and max were two)
        out.append(_plural(len(np.unique(s[s != 0])), "smoothing group"))
    if mesh.n_lines:
        out.append(_plural(mesh.n_lines, "line"))
    if mesh.n_points:
        out.append(_plural(mesh.n_points, "point"))
    if "polygons" not in keeps and not mesh.is_triangle_mesh():
        n = int((mesh.face_degrees() != 3).sum())
        if n:
            out.append(f"{_plural(n, 'polygon')} triangulated")
    return out


def _obj_losses(mesh) -> list[str]:
    """The definitions of the materials the mesh uses that it holds itself (a glTF's), and their
    embedded images: an OBJ written alone names them with usemtl but has no MTL file for them."""
    library = mesh.materials
    if library is None or not library.materials:
        return []
    used = np.unique(mesh.face_material[mesh.face_material >= 0]) if len(mesh.face_material) else []
    names = {mesh.material_names[i] for i in used} & set(library.materials)
    if not names:
        return []
    images = {t.path for n in names for t in library.materials[n].maps if t.path in library.images}
    out = [_plural(len(names), "material definition")]
    if images:
        out.append(_plural(len(images), "embedded texture image"))
    return [", ".join(out) + " (`meshtool package` writes them as MTL and image files)"]
