"""csg, the records handed between its phases (meshtool.ops.csg explains the method).

    Layout          the columns of the manifold3d vertex properties shared by all inputs
    PreparedInput   one input, triangulated and checked, as manifold3d vertex tuples
    Prepared        every input prepared: the property rows end to end, the scale, the original ids
    BooleanResult   manifold3d's result as numpy arrays: property vertices, triangles, runs, face ids
    Labelling       per result triangle: its input and input face, its place in the output; per
                    property vertex: the input tuple it is, if it came through unchanged
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...mesh import Mesh


@dataclass
class Layout:
    """Column layout of the manifold3d vertex properties shared by all inputs."""

    tex_dim: int        # 0 (no texcoords), 2 or 3
    has_normals: bool
    has_colors: bool

    @property
    def tex(self) -> slice:
        return slice(3, 3 + self.tex_dim)

    @property
    def normal(self) -> slice:
        s = 3 + self.tex_dim
        return slice(s, s + 3 if self.has_normals else s)

    @property
    def color(self) -> slice:
        s = self.normal.stop
        return slice(s, s + 3 if self.has_colors else s)

    @property
    def tuple_id(self) -> int:
        return self.color.stop

    @property
    def n_prop(self) -> int:
        return self.tuple_id + 1


@dataclass
class PreparedInput:
    """One input, triangulated and checked, as manifold3d vertex tuples."""

    mesh: Mesh              # triangle mesh
    tuple_position: np.ndarray   # int64 (U,) per manifold vertex: position index
    tuple_texcoord: np.ndarray   # int64 (U,) texcoord index or -1
    tuple_normal: np.ndarray     # int64 (U,) normal index or -1
    tri_verts: np.ndarray        # int64 (F, 3) manifold vertex of each corner
    merge_from: np.ndarray       # int64 (M,)
    merge_to: np.ndarray         # int64 (M,)
    face_has_texcoord: np.ndarray  # bool (F,)
    face_has_normal: np.ndarray    # bool (F,)


@dataclass
class Prepared:
    """Every input as it goes to manifold3d (phase "prepare" of csg)."""

    sources: list[str]           # names for messages, one per input
    tris: list[Mesh]             # the triangulated, checked inputs
    checked: list[bool]          # True: checked closed and oriented before manifold3d saw it
    layout: Layout
    inputs: list[PreparedInput]  # the tuples of tris[k]
    offsets: np.ndarray          # int64 (N + 1,) input k's rows are stacked[offsets[k]:offsets[k + 1]]
    stacked: np.ndarray          # float64 (U, n_prop) every input's property rows, end to end
    props: list[np.ndarray]      # input k's slice of stacked
    exponent: int                # x y z in stacked are scaled by 2^-exponent (see "Scale")
    first_id: int                # manifold3d original id of input 0 (input k: first_id + k)
    arrays: list[dict] | None    # the Mesh64 arguments of each input (dropped once used)


@dataclass
class BooleanResult:
    """manifold3d's result (phase "manifold_out" of csg), as numpy arrays."""

    vert_props: np.ndarray    # float64 (P, n_prop) property vertices
    tri_verts: np.ndarray     # int64 (F, 3) property vertex of each corner
    merge_from: np.ndarray    # int64 (M,) property vertices that are copies of ...
    merge_to: np.ndarray      # int64 (M,) ... these (one manifold vertex)
    run_index: np.ndarray     # int64 (R + 1,) run starts, in tri_verts entries
    run_input: np.ndarray     # int64 (R,) the input of each run
    face_id: np.ndarray       # int64 (F,) the input triangle of each result triangle
    run_backside: np.ndarray  # bool (R,) runs of a subtracted input (faces turned inward)


@dataclass
class Labelling:
    """Where each result triangle and property vertex comes from."""

    tri_run: np.ndarray      # int64 (F,) run of each manifold3d triangle
    order: np.ndarray        # int64 (F,) output face i is manifold3d triangle order[i]
    place: np.ndarray        # int64 (F,) manifold3d triangle f is output face place[f]
    tri_source: np.ndarray   # int64 (F,) input face of each triangle, into the inputs' faces end to end
    source_face: np.ndarray  # int64 (F,) the same per output face
    is_orig: np.ndarray      # bool (P,) property vertex is an input tuple passed through
    tuple_row: np.ndarray    # int64 (P,) that tuple's row in Prepared.stacked (0 where not is_orig)
    tuple_input: np.ndarray  # int64 (P,) the input of that row
