"""csg, the boolean via manifold3d: phases "manifold_in" (the inputs as Manifolds, inside-out ones
rejected or flipped), "boolean" and "manifold_out" (its result exported, then as numpy arrays).

Every call into manifold3d that can fail goes through import_mesh() and evaluated(), the one place
that knows how each supported release reports a failure: 3.x returns an empty Manifold whose
status() names the error, 4.x raises ManifoldError from the constructor and from any call that
evaluates a failed (lazy) result. Both come out here as an error name ("NotManifold", ...).
"""

from __future__ import annotations

import numpy as np

from ...errors import InputError, warn
from .checks import check_closed, closed_oriented, flip_faces
from .records import BooleanResult, Prepared, PreparedInput
from .tuples import reprepare_flipped

_I64 = np.int64


def to_manifolds(manifold3d, prep: Prepared, fix_orientation: bool) -> list:
    """One manifold3d.Manifold per input (InputError where manifold3d rejects it, or where it is
    inside out and not fix_orientation; flipped with a warning where fix_orientation)."""
    manifolds = []
    for k in range(len(prep.inputs)):
        man, error = import_mesh(manifold3d, prep.arrays[k])
        if not prep.checked[k] and (man is None or not _manifold_kept(man, prep.inputs[k])):
            # manifold3d refused the triangles or changed them: the exact test says what is wrong
            # (or that nothing is, e.g. a position where two sheets touch, which manifold3d splits)
            tri = prep.tris[k]
            if not closed_oriented(tri.corner_position.reshape(-1, 3), len(tri.positions)):
                check_closed(tri, prep.sources[k])  # raises, saying what is wrong
                raise InputError("not a closed, oriented surface", prep.sources[k])
        if error:
            raise InputError(f"manifold3d rejects the surface ({error})", prep.sources[k])
        manifolds.append(man)
    for k in range(len(prep.inputs)):
        # manifold3d's signed volume is the orientation test: no pass of our own over the triangles
        volume = manifolds[k].volume()
        if volume < 0:
            from ...core.geometry import volume_text

            source = prep.sources[k]
            shown = volume_text(volume, 3 * prep.exponent)  # manifold3d's volume is in scaled units
            if not fix_orientation:
                raise InputError(f"inside out (signed volume {shown}); use --fix-orientation to "
                                 "flip it", source)
            warn(f"{source}: inside out (signed volume {shown}), flipped")
            reprepare_flipped(prep, k, flip_faces(prep.tris[k]))
            manifolds[k] = _to_manifold(manifold3d, prep.arrays[k], source)
    prep.arrays = None
    return manifolds


def run_boolean(manifold3d, op: str, manifolds: list):
    """The boolean of the manifolds, evaluated (InputError if manifold3d fails)."""
    optype = {"union": manifold3d.OpType.Add, "intersection": manifold3d.OpType.Intersect,
              "difference": manifold3d.OpType.Subtract}[op]
    result = manifold3d.Manifold.batch_boolean(manifolds, optype) if len(manifolds) > 1 else manifolds[0]
    error = evaluated(manifold3d, result)  # booleans are lazy: evaluated here, so timed as the boolean
    if error:
        raise InputError(f"manifold3d failed ({error})")
    return result


def import_mesh(manifold3d, arrays: dict) -> tuple[object | None, str]:
    """(Manifold, "") for the Mesh64 arguments `arrays`, or (None, error name) where manifold3d
    refuses them (3.x: an error status, 4.x: ManifoldError)."""
    try:
        man = manifold3d.Manifold(manifold3d.Mesh64(**arrays))
    except _manifold_error(manifold3d) as exc:
        return None, _error_name(exc)
    status = man.status()
    return (man, "") if status == manifold3d.Error.NoError else (None, status.name)


def evaluated(manifold3d, man) -> str:
    """Evaluate a lazy Manifold (a boolean): "" if it succeeded, else the error's name."""
    try:
        man.num_tri()
        status = man.status()
    except _manifold_error(manifold3d) as exc:
        return _error_name(exc)
    return "" if status == manifold3d.Error.NoError else status.name


def _manifold_error(manifold3d) -> type | tuple:
    """manifold3d 4.x's exception class (3.x has none: nothing to catch)."""
    return getattr(manifold3d, "ManifoldError", ())


def _error_name(exc: Exception) -> str:
    """The Error enum's spelling of a ManifoldError's message ("Not manifold" -> "NotManifold")."""
    words = str(exc).replace("_", " ").split()
    return "".join(w[:1].upper() + w[1:] for w in words) or type(exc).__name__


def export(result) -> tuple:
    """manifold3d's export: its arrays (vert_properties, tri_verts) and lists (the binding builds a
    Python list of ints on each attribute read), as it hands them over."""
    out = result.to_mesh64()
    exported = (out.vert_properties, out.tri_verts, out.face_id, out.merge_from_vert, out.merge_to_vert,
                out.run_index, out.run_original_id)
    run_backside = np.array([out.backside(r) for r in range(len(exported[-1]))], dtype=bool)
    return exported + (run_backside,)


def as_arrays(exported: tuple, prep: Prepared) -> BooleanResult:
    """meshtool's conversion out: views where manifold3d's arrays already are what we need."""
    props, tri, face, merge_from, merge_to, run_index, run_id, run_backside = exported
    return BooleanResult(
        vert_props=np.asarray(props, dtype=np.float64).reshape(-1, prep.layout.n_prop),
        tri_verts=np.ascontiguousarray(tri, dtype=np.uint64).view(_I64).reshape(-1, 3),
        merge_from=_uint_list(merge_from), merge_to=_uint_list(merge_to),
        run_index=_uint_list(run_index), run_input=_uint_list(run_id) - prep.first_id,
        face_id=_uint_list(face), run_backside=run_backside)


def _manifold_kept(man, inp: PreparedInput) -> bool:
    """True when manifold3d took the triangles as they are: no error, and as many triangles, vertices
    (positions) and edges (3 F / 2) as the input has. Then every edge is used exactly twice, once
    each way: manifold3d reports an open or inconsistently oriented surface as NotManifold, and
    what it repairs instead changes a count (an edge used by four faces: its vertices are split;
    a face used both ways: the pair is removed; a position where two sheets touch: split)."""
    n_tri = len(inp.tri_verts)
    n_positions = len(inp.tuple_position) - len(inp.merge_from)
    return (man.num_tri() == n_tri and man.num_vert() == n_positions
            and 2 * man.num_edge() == 3 * n_tri)


def _to_manifold(manifold3d, arrays: dict, source: str):
    man, error = import_mesh(manifold3d, arrays)
    if error:
        raise InputError(f"manifold3d rejects the surface ({error})", source)
    return man


def _uint_list(values: list) -> np.ndarray:
    """int64 (n,) of a list of non-negative Python ints (manifold3d returns some arrays as lists):
    array.array packs them about 3x faster than np.array."""
    import array

    return np.frombuffer(array.array("Q", values), dtype=np.uint64).view(_I64)
