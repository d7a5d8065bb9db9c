"""Write the free-form samples of data/freeform (run: python data/freeform/make_freeform.py):

    bspline_curve.obj     a clamped cubic B-spline curve (7 control points, one double knot)
    nurbs_circle.obj      the unit circle as a rational quadratic B-spline: 9 control points on the
                          square around it, the corners weighted sqrt(2)/2, knots 0 0 0 1 1 2 2 3 3
                          4 4 4
    bezier_patch.obj      a bicubic Bezier patch (a saddle with a bump), texture vertices per control
    trimmed_surface.obj   a bicubic B-spline surface over [0, 1]^2 (2 x 2 spans), the plane z = 0
                          scaled to [0, 2]^2, trimmed to a square loop (curv2 of degree 1) with a
                          circular hole (a rational curv2 circle of radius 0.25 about (0.5, 0.5)):
                          area 4 - pi / 4 exactly
    trimmed_barrel.obj    a barrel of two bicubic Bezier patches (half circles of radius 1 at its
                          ends, bulging to 1.4 between them, z from 0 to 1), each with a circular
                          hole (the rational curv2 circle of radius 0.25 about (0.5, 0.5)): a
                          trimmed surface that curves both ways
    teapot.obj            the 32 bicubic Bezier patches of the Newell teapot (newell_teapot.py),
                          one group per part
    all_statements.obj    every free-form statement (vp cstype rat deg bmat step curv curv2 surf
                          parm trim hole scrv sp end con ctech stech bsp bzp cdc cdp res) among
                          polygons, groups and materials: the round-trip sample

The text is written here by hand (not by meshtool), so the files test the reader.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import newell_teapot  # noqa: E402

R2 = math.sqrt(2) / 2


def num(x: float) -> str:
    r = repr(float(x))
    return r[:-2] if r.endswith(".0") else r


def v(*xs) -> str:
    return "v " + " ".join(num(x) for x in xs)


def bspline_curve() -> str:
    pts = [(0, 0, 0), (1, 2, 0), (2, -1, 0.5), (3, 2, 1), (4, 0, 1), (5, 1, 0), (6, 0, 0)]
    return "\n".join([
        "# a clamped cubic B-spline curve", *(v(*p) for p in pts), "cstype bspline", "deg 3",
        "curv 0 3 1 2 3 4 5 6 7", "parm u 0 0 0 0 1 1.5 1.5 3 3 3 3", "end", ""])


CIRCLE = [(1, 0, 1), (1, 1, R2), (0, 1, 1), (-1, 1, R2), (-1, 0, 1), (-1, -1, R2), (0, -1, 1),
          (1, -1, R2), (1, 0, 1)]
CIRCLE_KNOTS = "0 0 0 1 1 2 2 3 3 4 4 4"


def nurbs_circle() -> str:
    return "\n".join([
        "# the unit circle: a rational quadratic B-spline, weights sqrt(2)/2 at the corners",
        *(v(x, y, 0, w) for x, y, w in CIRCLE), "cstype rat bspline", "deg 2",
        "curv 0 4 1 2 3 4 5 6 7 8 9", f"parm u {CIRCLE_KNOTS}", "end", ""])


def bezier_patch() -> str:
    lines = ["# a bicubic Bezier patch"]
    for j in range(4):
        for i in range(4):
            z = 0.5 * ((i - 1.5) ** 2 - (j - 1.5) ** 2) / 2.25 + (1.0 if (i, j) in ((1, 1), (2, 2))
                                                                  else 0.0)
            lines.append(v(i, j, z))
    lines += [f"vt {num(i / 3)} {num(j / 3)}" for j in range(4) for i in range(4)]
    lines += ["cstype bezier", "deg 3 3",
              "surf 0 1 0 1 " + " ".join(f"{k}/{k}" for k in range(1, 17)),
              "parm u 0 1", "parm v 0 1", "end", ""]
    return "\n".join(lines)


def trimmed_surface() -> str:
    lines = ["# a planar bicubic B-spline surface, trimmed to a square with a circular hole"]
    # Greville abscissae of knots 0 0 0 0 .5 1 1 1 1: the map (u, v) -> 2 (u, v) is reproduced
    greville = [0, 1 / 6, 0.5, 5 / 6, 1]
    lines += [v(2 * x, 2 * y, 0) for y in greville for x in greville]
    lines += ["vp 0 0", "vp 1 0", "vp 1 1", "vp 0 1"]
    lines += [f"vp {num(0.5 + 0.25 * x)} {num(0.5 + 0.25 * y)} {num(w)}" for x, y, w in CIRCLE]
    lines += ["cstype bezier", "deg 1", "curv2 1 2 3 4 1", "parm u 0 1 2 3 4", "end",
              "cstype rat bspline", "deg 2", "curv2 " + " ".join(str(k) for k in range(5, 14)),
              f"parm u {CIRCLE_KNOTS}", "end",
              "cstype bspline", "deg 3 3",
              "surf 0 1 0 1 " + " ".join(str(k) for k in range(1, 26)),
              "parm u 0 0 0 0 0.5 1 1 1 1", "parm v 0 0 0 0 0.5 1 1 1 1",
              "trim 0 4 1", "hole 0 4 2", "end", ""]
    return "\n".join(lines)


K = 4 / 3   # a cubic Bezier half circle: (0, -1) (K, -1) (K, 1) (0, 1)


def trimmed_barrel() -> str:
    lines = ["# a barrel of two bicubic Bezier patches, each with a circular hole"]
    halves = ([(0, -1), (K, -1), (K, 1), (0, 1)], [(0, 1), (-K, 1), (-K, -1), (0, -1)])
    for half in halves:
        for k, z in enumerate((0, 1 / 3, 2 / 3, 1)):
            scale = 1.0 if k in (0, 3) else 1.4
            lines += [v(x * scale, y * scale, z) for x, y in half]
    lines += [f"vp {num(0.5 + 0.25 * x)} {num(0.5 + 0.25 * y)} {num(w)}" for x, y, w in CIRCLE]
    lines += ["cstype rat bspline", "deg 2", "curv2 " + " ".join(str(k) for k in range(1, 10)),
              f"parm u {CIRCLE_KNOTS}", "end", "cstype bezier", "deg 3 3"]
    for first in (1, 17):
        lines += ["surf 0 1 0 1 " + " ".join(str(k) for k in range(first, first + 16)),
                  "parm u 0 1", "parm v 0 1", "hole 0 4 1", "end"]
    return "\n".join(lines + [""])


PARTS = [("rim", 4), ("body", 8), ("handle", 4), ("spout", 4), ("lid", 8), ("bottom", 4)]


def teapot() -> str:
    lines = ["# the Newell teapot: 32 bicubic Bezier patches (public domain data)"]
    lines += [v(*p) for p in newell_teapot.vertices()]
    lines += ["cstype bezier", "deg 3 3"]
    patches = iter(newell_teapot.patches())
    for name, count in PARTS:
        lines.append(f"g {name}")
        for _ in range(count):
            lines += ["surf 0 1 0 1 " + " ".join(str(k) for k in next(patches)),
                      "parm u 0 1", "parm v 0 1", "end"]
    return "\n".join(lines + [""])


def all_statements() -> str:
    grid = [v(i, j, 0.1 * i * j) for j in range(4) for i in range(4)]
    return "\n".join([
        "mtllib m.mtl", *grid, "v 0 0 0 2", "vt 0 0", "vt 1 0", "vt 1 1", "vn 0 0 1",
        "vp 0.1 0.1", "vp 0.9 0.1", "vp 0.9 0.9", "vp 0.1 0.9", "vp 0.5", "vp 0.25 0.75 2",
        "o thing", "g polygons", "usemtl red", "s 1", "f 1/1/1 2/2/1 6/3/1", "l 1 2 3",
        "g curves", "usemtl blue", "s 2",
        "cstype bezier", "deg 1", "ctech cparm 2", "curv2 1 2 3 4 1", "parm u 0 1 2 3 4", "end",
        "curv2 -3 -2", "parm u 0 1", "end",
        "cstype rat bspline", "deg 2", "ctech curv 0.01 5",
        "curv 0 1 1 2 3 17", "parm u 0 0 0 0.5 1 1 1", "sp 5", "end",
        "cstype bezier", "deg 3 3", "stech cparma 2 3",
        "surf 0 1 0 1 1/1 2/2 3/3 4/1 5 6 7 8 9 10 11 12 13 14 15 16",
        "parm u 0 1", "parm v 0 1", "trim 0 4 1", "scrv 0 1 2", "sp 6", "end",
        "stech cparmb 1",
        "surf 0 1 0 1 1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16",
        "parm u 0 1", "parm v 0 1", "hole 0 4 1", "end",
        "con 1 0 4 1 2 0 4 1",
        "cstype bmatrix", "deg 3", "step 3",
        "bmat u 1 -3 3 -1 0 3 -6 3 0 0 3 -3 0 0 0 1", "stech cspace 0.5",
        "curv 0 1 1 2 3 4", "parm u 0 1", "end",
        "cstype cardinal", "curv 0 1 1 2 3 4 5", "parm u 0 1 2", "end",
        "cstype taylor", "deg 2", "curv 0.5 1 1 2 3", "parm u 0 1", "end",
        "cstype bmatrix", "deg 1 1", "step 1 1", "bmat u 1 -1 0 1", "bmat v 1 -1 0 1",
        "stech curv 0.1 10", "surf 0 1 0 1 1 2 5 6", "parm u 0 1", "parm v 0 1", "end",
        "g legacy", "res 5 6", "bzp " + " ".join(str(k) for k in range(1, 17)),
        "bsp " + " ".join(str(k) for k in range(16, 0, -1)),
        "cdp " + " ".join(str(k) for k in range(1, 17)), "cdc 1 2 3 4 5",
        "g polygons", "usemtl red", "s 1", "f 2 3 7", ""])


FILES = {"bspline_curve.obj": bspline_curve, "nurbs_circle.obj": nurbs_circle,
         "bezier_patch.obj": bezier_patch, "trimmed_surface.obj": trimmed_surface,
         "trimmed_barrel.obj": trimmed_barrel, "teapot.obj": teapot,
         "all_statements.obj": all_statements}


def main(out: Path = HERE) -> None:
    for name, make in FILES.items():
        (out / name).write_text(make())


if __name__ == "__main__":
    main()
