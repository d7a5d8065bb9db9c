"""Marching cubes and marching squares: the iso-surface (iso-line) of a sampled scalar field.

Axis convention: volume[i, j, k] is the value at origin + (i, j, k) * spacing = (x, y, z); an
image[i, j] is the value at origin + (i, j) * spacing = (x, y) (z = 0, or origin's third number).

    marching_cubes(volume, iso, spacing, origin) -> Mesh    triangles, indexed, oriented outward
    marching_squares(image, iso, spacing, origin) -> Mesh   'l' polylines, closed loops closed
    closed_lines(mesh) -> int                                how many of those are closed loops
    marching_cubes_slabs(shape, planes, ...) -> Mesh         the same, fed slab by slab (implicit)

Definitions shared by both:
- A grid point is *inside* when its value is < iso, else outside (a value exactly equal to iso is
  outside). Triangles face outward (toward values >= iso); contour lines run with the inside on
  their left (counter-clockwise around an inside region, seen from +z).
- One vertex on each grid edge whose ends are inside and outside, at the linear interpolation of the
  two values; cells share those vertices (global edge numbering), so the output is indexed and
  watertight wherever the surface closes inside the box.
- A cell face with alternating corners (inside, outside, inside, outside) is ambiguous; it is
  resolved by the asymptotic decider on that face (the sign of the bilinear interpolant at its
  saddle point, computed from the face's own four values in a fixed order), so the two cells that
  share the face always make the same choice: no cracks. Inside a cell every closed curve of face
  segments becomes one polygon (a disk), triangulated with diagonals that never lie in a cell face.
- Configurations whose face segments agree with the classic case table (Lorensen & Cline, as
  tabulated by P. Bourke and used by libigl and VTK) use that table's triangles, so on fields
  without ambiguous faces the output equals theirs triangle for triangle.
- A cell whose face decisions make a loop that winds around the cell (every triangulation of it
  would need a diagonal lying in a cell face; the configurations MC33 resolves with an inner
  vertex) gets one extra vertex, at the mean of the loop's vertices, and the loop is fanned around
  it. Smooth fields rarely have such cells; white noise has them in about 2% of its cells.
- A vertex that lands on a grid point (a value equal to iso, or within 1e-10 of an edge from it)
  is put exactly there and welded with the other vertices on that point; triangles that collapse
  are dropped, so no triangle has zero area and no two vertices coincide. Where welding would make
  an edge non-manifold (the surface touches itself at that point), the point's vertices are instead
  nudged 1e-6 of an edge away from it along their edges.

One job per module:

    tables    the cell's geometry, the classic table, the configurations' triangles (cube_tables,
              square_tables), built once per process
    cubes     marching cubes over slabs of planes (vectorized, temporaries proportional to a slab)
    squares   marching squares and the chaining of segments into polylines
    weld      welding vertices on grid points (edge topology from meshtool.core.topology)
    grid      option checks (UsageError), finiteness of the field, the empty-result message
"""

from .cubes import marching_cubes, marching_cubes_slabs, slab_planes
from .grid import check_finite, check_grid_args, check_iso, empty_result_message
from .squares import chain_segments, closed_lines, marching_squares
from .tables import configuration_triangles, cube_tables, square_tables

__all__ = ["chain_segments", "check_finite", "check_grid_args", "check_iso", "closed_lines",
           "configuration_triangles", "cube_tables", "empty_result_message", "marching_cubes",
           "marching_cubes_slabs", "marching_squares", "slab_planes", "square_tables"]
