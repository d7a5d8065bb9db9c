"""meshtool transform IN [-o OUT] STEP...: translate, scale, rotate, mirror, shear, matrix, center, fit.

Steps apply in the order they are given on the command line. click hands each option its values
separately, so the interleaving (`--translate ... --rotate ... --translate ...`) is read from the
parser's record of the order in which options appeared (OrderedStepsCommand below).
"""

from __future__ import annotations

import click

from . import common

STEP_OPTIONS = ("translate", "scale", "rotate", "mirror", "shear", "matrix", "center", "fit")
_ORDER_KEY = "meshtool.transform.order"


class OrderedStepsCommand(click.Command):
    """A click.Command that remembers the order in which its options appeared (with repeats)."""

    def make_parser(self, ctx):
        parser = super().make_parser(ctx)
        parse = parser.parse_args

        def parse_and_record(args):
            opts, rest, order = parse(args=args)
            ctx.meta[_ORDER_KEY] = [param.name for param in order]
            return opts, rest, order

        parser.parse_args = parse_and_record
        return parser


class NumbersType(click.ParamType):
    """Comma- (or space-) separated numbers, as many as one of `counts`."""

    def __init__(self, counts, what, metavar):
        self.counts, self.what, self.metavar = counts, what, metavar
        self.name = metavar

    def get_metavar(self, param, ctx=None):
        return self.metavar

    def convert(self, value, param, ctx):
        if isinstance(value, (list, tuple)):
            return value
        return common.parse_numbers(value, self.counts, self.what, ctx, param)


class RotateType(click.ParamType):
    name = "AXIS,DEG"

    def get_metavar(self, param, ctx=None):
        return "AXIS,DEG"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        head, _, rest = value.partition(",")
        if head.strip().lower() in ("x", "y", "z"):
            deg = common.parse_numbers(rest, (1,), "expected AXIS,DEGREES with AXIS x, y or z", ctx, param)
            return (head.strip().lower(), deg[0])
        nums = common.parse_numbers(value, (4,), "expected x|y|z,DEGREES or AX,AY,AZ,DEGREES", ctx, param)
        if not any(nums[:3]):
            self.fail(f"'{value}': the rotation axis (0, 0, 0) has no direction", param, ctx)
        return (tuple(nums[:3]), nums[3])


class ShearType(click.ParamType):
    name = "AB,K"

    def get_metavar(self, param, ctx=None):
        return "AB,K"

    def convert(self, value, param, ctx):
        if isinstance(value, tuple):
            return value
        axes, _, rest = value.partition(",")
        axes = axes.strip().lower()
        if len(axes) != 2 or any(a not in "xyz" for a in axes) or axes[0] == axes[1]:
            self.fail(f"'{value}': expected AB,K with A, B two different axes of x, y, z "
                      "(a += K * b)", param, ctx)
        k = common.parse_numbers(rest, (1,), "expected AB,K (for example xy,0.5: x += 0.5 y)", ctx, param)
        return (axes, k[0])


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
    import numpy as np

    from ..ops.transform import compose, determinant_text, transform

    values = {"translate": list(translate), "scale": list(scale), "rotate": list(rotate),
              "mirror": list(mirror), "shear": list(shear), "matrix": list(matrix),
              "center": [()] * center, "fit": list(fit)}
    order = [name for name in click.get_current_context().meta.get(_ORDER_KEY, ())
             if name in STEP_OPTIONS]
    steps = []
    for name in order:
        value = values[name].pop(0)
        if name == "translate":
            steps.append((name, tuple(value)))
        elif name == "scale":
            steps.append((name, tuple(value)))
        elif name in ("rotate", "shear"):
            steps.append((name, value))
        elif name == "mirror":
            steps.append((name, (value,)))
        elif name == "matrix":
            steps.append((name, (np.array(value).reshape(4, 4),)))
        elif name == "center":
            steps.append((name, ()))
        elif name == "fit":
            steps.append((name, (value,)))
    mesh = common.read_mesh(input)
    if not steps:  # nothing to do: not even the renormalization of normals an identity would do
        common.write_mesh(mesh, output, precision, source=input)
        common.report("transform: no steps given, mesh written unchanged", {"steps": 0, "determinant": 1.0})
        return
    m = compose(mesh, steps)
    result = transform(mesh, m)
    common.write_mesh(result, output, precision, source=input)
    summary = f"transform: {len(steps)} step(s), determinant {determinant_text(m)}"
    if np.linalg.slogdet(m)[0] < 0:
        summary += f": mirrored, corner order reversed in {mesh.n_faces} face(s) and {mesh.n_lines} line(s)"
    common.report(summary, {"steps": len(steps), "determinant": float(np.linalg.det(m)),
                            "mirrored": bool(np.linalg.slogdet(m)[0] < 0), "faces": mesh.n_faces})
    if crosscheck:
        from ..refs.transform import crosscheck_transform

        click.get_current_context().exit(common.print_crosscheck(crosscheck_transform(mesh, result, m)))
