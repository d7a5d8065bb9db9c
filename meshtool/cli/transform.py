"""meshtool transform IN [-o OUT] STEP...: translate, scale, rotate, mirror, shear, matrix, center, fit.

Steps apply in the order they are given on the command line. click hands each option its values
separately, so the interleaving (`--translate ... --rotate ... --translate ...`) is read from the
parser's record of the order in which options appeared (OrderedStepsCommand below).
"""

from __future__ import annotations

import click

from . import common
from .params import NumbersType, RotateType, ShearType

STEP_OPTIONS = ("translate", "scale", "rotate", "mirror", "shear", "matrix", "center", "fit")


class OrderedStepsCommand(click.Command):
    """A click.Command that remembers the order in which its options appeared (with repeats)."""

    def make_parser(self, ctx):
        parser = super().make_parser(ctx)
        parse = parser.parse_args

        def parse_and_record(args):
            opts, rest, order = parse(args=args)
            common.State.of(ctx).option_order = [param.name for param in order]
            return opts, rest, order

        parser.parse_args = parse_and_record
        return parser


@click.command("transform", cls=OrderedStepsCommand, epilog="""\b
Examples:
  meshtool transform data/cube.obj --center --fit 2 --rotate x,-90 -o out.obj
  meshtool transform data/sphere.obj --scale 0.8 --translate 0.9,0.9,0.9 -o ball.obj
  meshtool transform data/cube.obj --mirror x --crosscheck -o mirrored.obj
""")
@common.input_argument()
@common.output_options()
@click.option("--translate", multiple=True, type=NumbersType((3,), "expected X,Y,Z", "X,Y,Z"),
              help="Move by (X, Y, Z).")
@click.option("--scale", multiple=True, type=NumbersType((1, 3), "expected S or X,Y,Z", "S|X,Y,Z"),
              help="Scale about the origin, uniformly by S or per axis.")
@click.option("--rotate", multiple=True, type=RotateType(),
              help="Rotate DEG degrees about the x, y or z axis, or about the axis (AX,AY,AZ) given "
                   "as AX,AY,AZ,DEG; counter-clockwise looking down the axis at the origin.")
@click.option("--mirror", multiple=True, type=click.Choice(["x", "y", "z"]),
              help="Reflect through the plane AXIS = 0 (faces are re-wound to stay outward).")
@click.option("--shear", multiple=True, type=ShearType(),
              help="AB,K: coordinate A += K * coordinate B (for example xy,0.5).")
@click.option("--matrix", multiple=True,
              type=NumbersType((16,), "expected 16 numbers (a row-major 4x4 matrix)", "M00,...,M33"),
              help="A row-major 4x4 homogeneous matrix (16 numbers, commas or spaces); a projective "
                   "last row divides by w.")
@click.option("--center", count=True, help="Move the bounding-box centre (at this point of the steps) "
                                           "to the origin.")
@click.option("--fit", multiple=True, type=click.FloatRange(min=0, min_open=True), metavar="S",
              help="Scale uniformly about the bounding-box centre so the largest extent becomes S.")
@click.option("--crosscheck", is_flag=True,
              help="Recompute positions and normals with plain numpy from the composed matrix "
                   "(homogeneous coordinates, a linear solve for normals); exit 1 on a deviation.")
@common.global_options()
def command(input, output, precision, translate, scale, rotate, mirror, shear, matrix, center, fit,
            crosscheck):
    """Transform INPUT by the steps given, in the order given (the first applies first).

    Positions move as points, normals by the inverse transpose (renormalized), texcoords stay.
    A mirroring transform (negative determinant) reverses the corners of every face and line so
    that outward faces stay outward. A singular or non-finite matrix, or a projective one sending
    a position to w <= 0, is an error (exit 3).
    """
    from ..ops.transform import compose, determinant_text, transform, transform_report

    # each option's values as step arguments, taken in the order the options were given
    values = {"translate": list(translate), "scale": list(scale), "rotate": list(rotate),
              "mirror": [(a,) for a in mirror], "shear": list(shear), "matrix": list(matrix),
              "center": [()] * center, "fit": [(s,) for s in fit]}
    steps = [(name, tuple(values[name].pop(0))) for name in common.State.of().option_order
             if name in STEP_OPTIONS]
    mesh = common.read_mesh(input)
    if not steps:  # nothing to do: not even the renormalization of normals an identity would do
        common.write_mesh(mesh, output, precision, source=input)
        common.report("transform: no steps given, mesh written unchanged", {"steps": 0, "determinant": 1.0})
        return
    m = compose(mesh, steps)
    result = transform(mesh, m)
    common.write_mesh(result, output, precision, source=input)
    summary = transform_report(mesh, m, len(steps))
    common.report(f"transform: {len(steps)} step(s), determinant {determinant_text(m)}"
                  + (f": mirrored, corner order reversed in {mesh.n_faces} face(s) and {mesh.n_lines} "
                     "line(s)" if summary["mirrored"] else ""), summary)
    if crosscheck:
        from ..refs.transform import crosscheck_transform

        common.crosscheck_end(crosscheck_transform, mesh, result, m)
