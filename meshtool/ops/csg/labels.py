"""csg, attribute transfer: where each result triangle and property vertex comes from (Labelling),
and the result's texcoord and normal tables with each corner's index into them (see "How
attributes travel" in meshtool.ops.csg).

Whatever depends only on a property vertex is computed once per property vertex (P, about a sixth
of the corners) and handed to the corners by one gather each.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...core.native import load
from .checks import KERNEL
from .records import BooleanResult, Labelling, Prepared

_I64 = np.int64


def label(prep: Prepared, res: BooleanResult) -> Labelling:
    """The input, input face and output place of each result triangle, and the input tuple each
    property vertex is if it came through unchanged."""
    native = load(KERNEL)
    tris = prep.tris
    tri_run = np.repeat(np.arange(len(res.run_input), dtype=_I64), np.diff(res.run_index) // 3)
    tri_input = res.run_input[tri_run]
    # faces in input order, then by input face (stable: the pieces of one face in manifold3d's
    # order): neighbouring faces keep their usemtl/g runs together
    n_face_max = max(m.n_faces for m in tris)
    order, place = native.stable_order(tri_input * n_face_max + res.face_id, len(tris) * n_face_max)
    # the input tuple each property vertex is, if it came through unchanged (else -1)
    pv_tuple = native.pass_through(res.vert_props, prep.stacked, prep.layout.tuple_id)
    is_orig = pv_tuple >= 0
    g = np.where(is_orig, pv_tuple, 0)
    tuple_input = np.searchsorted(prep.offsets, g, side="right") - 1
    # per manifold3d triangle: the input face it came from, as an index into the inputs' faces end
    # to end (source_face: the same per output face)
    face_off = np.zeros(len(tris) + 1, dtype=_I64)
    np.cumsum([m.n_faces for m in tris], out=face_off[1:])
    tri_source = face_off[tri_input] + res.face_id
    return Labelling(tri_run=tri_run, order=order, place=place, tri_source=tri_source,
                     source_face=tri_source[order], is_orig=is_orig, tuple_row=g, tuple_input=tuple_input)


def texcoord_table(prep: Prepared, res: BooleanResult, lab: Labelling) -> tuple[np.ndarray, np.ndarray]:
    """(texcoords (A, 2|3), corner_texcoord int64 (C,)) of the result."""
    layout = prep.layout
    if not layout.tex_dim:
        return np.zeros((0, 2)), np.full(3 * len(res.tri_verts), -1, dtype=_I64)
    return _corner_table(res, lab, _Attribute(
        tri_has=np.concatenate([i.face_has_texcoord for i in prep.inputs])[lab.tri_source], tri_flip=None,
        pv_attr=np.concatenate([i.tuple_texcoord for i in prep.inputs])[lab.tuple_row],
        input_tables=[m.texcoords for m in prep.tris], pv_values=res.vert_props[:, layout.tex],
        width=layout.tex_dim, normalize=False))


def normal_table(prep: Prepared, res: BooleanResult, lab: Labelling) -> tuple[np.ndarray, np.ndarray]:
    """(normals (A, 3), corner_normal int64 (C,)) of the result; a subtracted input's negated."""
    layout = prep.layout
    if not layout.has_normals:
        return np.zeros((0, 3)), np.full(3 * len(res.tri_verts), -1, dtype=_I64)
    return _corner_table(res, lab, _Attribute(
        tri_has=np.concatenate([i.face_has_normal for i in prep.inputs])[lab.tri_source],
        tri_flip=res.run_backside[lab.tri_run],
        pv_attr=np.concatenate([i.tuple_normal for i in prep.inputs])[lab.tuple_row],
        input_tables=[m.normals for m in prep.tris], pv_values=res.vert_props[:, layout.normal],
        width=3, normalize=True))


@dataclass
class _Attribute:
    """One corner attribute (texcoords or normals) as _corner_table takes it.

    tri_has       bool (F,) manifold3d triangles that get one
    tri_flip      bool (F,) or None: triangles of a subtracted mesh, normals negated and keyed apart
    pv_attr       int64 (P,) per property vertex passed through: its input's attribute index (-1 none)
    input_tables  each input's table of the attribute
    pv_values     float64 (P, k) the attribute as manifold3d carried (interpolated on the cut)
    width         columns of the output table
    normalize     renormalise the interpolated values (normals)
    """

    tri_has: np.ndarray
    tri_flip: np.ndarray | None
    pv_attr: np.ndarray
    input_tables: list
    pv_values: np.ndarray
    width: int
    normalize: bool


def _corner_table(res: BooleanResult, lab: Labelling, a: _Attribute) -> tuple[np.ndarray, np.ndarray]:
    """(table (A, width), corner index (C,)) of one corner attribute (texcoords or normals).

    A corner whose property vertex came through unchanged reuses its input's entry (key: index in
    the concatenated input tables, so the output keeps the input's order); every other property
    vertex gets an entry of its own (key: n_input_entries + property vertex). A flipped face's
    corners take the key + n_keys. Keys are ranked per (side, property vertex) pair, once
    (meshtool.ops._csg.corner_labels).
    """
    tri_has, tri_flip, pv_attr, pv_values = a.tri_has, a.tri_flip, a.pv_attr, a.pv_values
    n_pv = len(pv_values)
    off = np.zeros(len(a.input_tables) + 1, dtype=_I64)
    np.cumsum([len(t) for t in a.input_tables], out=off[1:])
    n_in = int(off[-1])
    orig = lab.is_orig & (pv_attr >= 0)
    pv_key = np.where(orig, off[lab.tuple_input] + pv_attr, n_in + np.arange(n_pv, dtype=_I64))
    every = bool(tri_has.all())
    n_keys = n_in + n_pv
    flip = tri_flip is not None and bool(tri_flip.any())
    labels, used = load(KERNEL).corner_labels(
        res.tri_verts, lab.place, np.ascontiguousarray(tri_flip).view(np.uint8) if flip else None,
        None if every else np.ascontiguousarray(tri_has).view(np.uint8), pv_key, max(n_keys, 1))
    # used is sorted: [input entries, new entries] (then the same again, flipped): slices, no masks
    segments = [(0, np.searchsorted(used, n_keys), 0)]
    if flip:
        segments = [(0, segments[0][1], 0), (segments[0][1], len(used), n_keys)]
    input_tables = [np.ascontiguousarray(t, dtype=np.float64) for t in a.input_tables]
    table = np.empty((len(used), a.width), dtype=np.float64)
    for lo, hi, shift in segments:
        mid = lo + int(np.searchsorted(used[lo:hi], shift + n_in))
        # the input entries, gathered from each input's table (rows ascending, so input by input)
        rows = used[lo:mid] - shift
        cut = lo + np.searchsorted(rows, off)
        for k, t in enumerate(input_tables):
            part = table[cut[k]:cut[k + 1]]
            if len(part):
                load(KERNEL).gather_rows(part, 0, t, rows[cut[k] - lo:cut[k + 1] - lo] - off[k])
                part[:, t.shape[1]:] = 0.0  # 2-column texcoords in a 3-column table
        values = pv_values[used[mid:hi] - shift - n_in]
        if a.normalize:
            # interpolated normals are shorter than unit length: renormalise
            length = np.sqrt(np.einsum("ij,ij->i", values, values))[:, None]
            values = np.divide(values, length, out=np.zeros_like(values), where=length > 0)
        table[mid:hi, :values.shape[1]] = values
        table[mid:hi, values.shape[1]:] = 0.0
        if shift:
            np.negative(table[lo:hi], out=table[lo:hi])
    return table, labels
