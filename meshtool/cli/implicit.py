"""meshtool implicit EXPR --bounds X0,Y0,Z0,X1,Y1,Z1 --resolution N|NX,NY,NZ: a formula's zero set."""

from __future__ import annotations

import click

from . import common


def _resolution(ctx, param, value):
    numbers = common.numbers_callback((1, 3), "expected N or NX,NY,NZ (grid points per axis)")(
        ctx, param, value)
    if any(not n.is_integer() or n < 2 for n in numbers):
        raise click.BadParameter(f"'{value}': grid points per axis must be whole numbers >= 2",
                                 ctx=ctx, param=param)
    return [int(n) for n in numbers]


@click.command("implicit", epilog="""\b
Examples:
  meshtool implicit "x^2 + y^2 + z^2 - 1" --bounds -1.5,-1.5,-1.5,1.5,1.5,1.5 -o sphere.obj
  meshtool implicit "max(box(1, 1, 1), -sphere(1.3))" --bounds -1.2,-1.2,-1.2,1.2,1.2,1.2 -o carved.obj
  meshtool implicit "smooth_union(torus(1, 0.3), sphere(0, 0, 0.4, 0.75), 0.2)" \\
      --bounds -1.5,-1.5,-0.5,1.5,1.5,1.3 --normals -o toy.obj
""")
@click.argument("expr", metavar="EXPR")
@click.option("--bounds", required=True, metavar="X0,Y0,Z0,X1,Y1,Z1",
              callback=common.numbers_callback((6,), "expected 6 numbers X0,Y0,Z0,X1,Y1,Z1"),
              help="The box sampled: its lower and upper corner.")
@click.option("--resolution", default="64", show_default=True, metavar="N|NX,NY,NZ", callback=_resolution,
              help="Grid points per axis (N - 1 cells), the first and last on the bounds.")
@click.option("--iso", type=common.FLOAT, default=0.0, show_default=True, help="The surface is EXPR = ISO.")
@click.option("--normals", is_flag=True,
              help="Write vertex normals from EXPR's gradient (central differences), outward.")
@click.option("--max-cells", type=click.IntRange(min=1), default=512 ** 3, show_default=True, metavar="N",
              help="Refuse a grid of more cells than N (before allocating anything).")
@common.output_options()
@click.option("--crosscheck", is_flag=True,
              help="Sample the grid whole and compare with libigl, scikit-image and VTK (flying edges); "
                   "exit 1 on a deviation.")
@common.global_options()
def command(expr, bounds, resolution, iso, normals, max_cells, output, precision, crosscheck):
    """Triangulate the surface EXPR = 0 (EXPR negative inside) by marching cubes.

    EXPR is a formula in x, y, z: numbers, + - * / ^ (or **), parentheses, abs sqrt exp log sin cos
    tan floor atan2 min max clamp, pi, and the shapes sphere([cx,cy,cz,]r),
    box([cx,cy,cz,]hx,hy,hz), torus([cx,cy,cz,]R,r), cylinder([cx,cy,cz,]r,h),
    smooth_union(a,b,k) (smin) and smooth_intersection(a,b,k) (smax). min is union, max
    intersection, max(a, -b) difference. Anything else is refused (exit 3) before it runs.
    """
    from ..ops.implicit import check_sample_grid, implicit

    shape = resolution * 3 if len(resolution) == 1 else resolution
    if crosscheck:
        check_sample_grid(bounds, shape)  # refused before any work, nothing written
    with common.stage("evaluating and marching"):
        mesh = implicit(expr, bounds, resolution, iso=iso, normals=normals, max_cells=max_cells)
    common.write_mesh(mesh, output, precision)
    common.report(f"implicit: grid {shape[0]}x{shape[1]}x{shape[2]}, {len(mesh.positions)} vertices, "
                  f"{mesh.n_faces} triangles" + (", normals from the gradient" if normals else ""),
                  {"grid": list(shape), "vertices": len(mesh.positions), "triangles": mesh.n_faces,
                   "normals": bool(normals)})
    if crosscheck:
        from ..ops.implicit import sample_grid
        from ..refs.marching import crosscheck_implicit

        # the grid sampled whole, by the op itself: the references march the same values
        common.crosscheck_end(lambda: crosscheck_implicit(expr, *sample_grid(expr, bounds, shape), iso, mesh))
