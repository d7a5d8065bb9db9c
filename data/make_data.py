"""Make the small sample meshes in data/ (run: python data/make_data.py; outputs are committed).

    cube.obj         8 positions, 6 outward quads, v/vt/vn corners: a UV strip around the sides
                     (seam where it wraps) plus separate top and bottom islands; 6 face normals
    mixed.obj        triangles, quads, a hexagon with collinear corners and a concave L-shaped
                     hexagon; groups, materials, smoothing groups (1, 2, off); partial corner attributes
    lines_points.obj polylines (one closed) with v/vt corners, and points, in groups
    sphere.obj       closed UV sphere, 16 x 32, triangles with v/vt/vn (UV seam at u = 0 / 1)

Written with plain string formatting (not meshtool's writer), so the tests check the reader
against files it did not produce.
"""

from pathlib import Path

import numpy as np

HERE = Path(__file__).parent


def cube() -> str:
    return """# unit cube [-1, 1]^3: quads with texcoords and normals
mtllib cube.mtl
o cube
v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
# side strip: bottom row v = 1/3, top row v = 2/3, u = 0 .. 1 (seam at u = 0 / 1)
vt 0 0.333333
vt 0.25 0.333333
vt 0.5 0.333333
vt 0.75 0.333333
vt 1 0.333333
vt 0 0.666667
vt 0.25 0.666667
vt 0.5 0.666667
vt 0.75 0.666667
vt 1 0.666667
# top island
vt 0 0.7
vt 0.25 0.7
vt 0.25 0.95
vt 0 0.95
# bottom island
vt 0.25 0.05
vt 0.25 0.3
vt 0 0.3
vt 0 0.05
vn 0 -1 0
vn 1 0 0
vn 0 1 0
vn -1 0 0
vn 0 0 1
vn 0 0 -1
usemtl red
s off
f 1/1/1 2/2/1 6/7/1 5/6/1
f 2/2/2 3/3/2 7/8/2 6/7/2
f 3/3/3 4/4/3 8/9/3 7/8/3
f 4/4/4 1/5/4 5/10/4 8/9/4
f 5/11/5 6/12/5 7/13/5 8/14/5
f 1/15/6 4/16/6 3/17/6 2/18/6
"""


def mixed() -> str:
    lines = ["# mixed polygons with groups, materials and smoothing groups", "mtllib mixed.mtl"]
    # a 4 x 3 grid of positions in z = 0 (index y * 4 + x + 1), then an L-shaped outline at x = 5..7
    for y in range(3):
        for x in range(4):
            lines.append(f"v {x} {y} 0")
    for x, y in [(5, 0), (7, 0), (7, 1), (6, 1), (6, 2), (5, 2)]:
        lines.append(f"v {x} {y} 0.5")
    for y in range(3):
        for x in range(4):
            lines.append(f"vt {x / 3:.6g} {y / 2:.6g}")
    lines.append("vn 0 0 1")
    lines += [
        "g left",
        "usemtl blue",
        "s 1",
        "f 1/1 2/2 6/6 5/5",
        "f 2/2 3/3 7/7",
        "f 2/2 7/7 6/6",
        "g right",
        "usemtl green",
        "s 2",
        "# a hexagon whose sides hold collinear corners (a rectangle 2..3 x 0..2)",
        "f 3 4 8 12 11 7",
        "g top",
        "usemtl blue",
        "s off",
        "f 5/5/1 6/6/1 10/10/1 9/9/1",
        "f 6//1 7//1 11//1 10//1",
        "g lshape",
        "usemtl green",
        "# concave L-shaped hexagon, relative indices",
        "f -6//1 -5//1 -4//1 -3//1 -2//1 -1//1",
    ]
    return "\n".join(lines) + "\n"


def lines_points() -> str:
    return """# polylines and points
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 2 0 0
v 3 1 0
v 4 0 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
g loop
l 1/1 2/2 3/3 4/4 1/1
g zigzag
l 5 6 7
g markers
p 5 6
p 7
"""


def sphere(n_lat=16, n_lon=32) -> str:
    theta = np.linspace(0, np.pi, n_lat + 1)
    phi = np.linspace(0, 2 * np.pi, n_lon + 1)
    out = ["# UV sphere, radius 1: triangles with v/vt/vn"]
    # positions: north pole, rings 1..n_lat-1 with n_lon points, south pole
    pos = [(0.0, 0.0, 1.0)]
    for i in range(1, n_lat):
        for j in range(n_lon):
            t, p = theta[i], phi[j]
            pos.append((np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)))
    pos.append((0.0, 0.0, -1.0))
    for p in pos:
        out.append("v " + " ".join(f"{c:.9f}" for c in p))
    # texcoords: a (n_lat + 1) x (n_lon + 1) grid, the u = 1 column duplicating u = 0 (the seam)
    for i in range(n_lat + 1):
        for j in range(n_lon + 1):
            out.append(f"vt {j / n_lon:.9f} {1 - i / n_lat:.9f}")
    for p in pos:
        out.append("vn " + " ".join(f"{c:.9f}" for c in p))

    def vid(i, j):  # position index (1-based) of ring i, column j
        if i == 0:
            return 1
        if i == n_lat:
            return len(pos)
        return 1 + (i - 1) * n_lon + (j % n_lon) + 1

    def tid(i, j):
        return i * (n_lon + 1) + j + 1

    def corner(i, j):
        v = vid(i, j)
        return f"{v}/{tid(i, j)}/{v}"

    for i in range(n_lat):
        for j in range(n_lon):
            a, b, c, d = (i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)
            if i == 0:
                out.append(f"f {corner(*a)} {corner(*b)} {corner(*c)}")
            elif i == n_lat - 1:
                out.append(f"f {corner(*a)} {corner(*b)} {corner(*d)}")
            else:
                out.append(f"f {corner(*a)} {corner(*b)} {corner(*c)}")
                out.append(f"f {corner(*a)} {corner(*c)} {corner(*d)}")
    return "\n".join(out) + "\n"


def main():
    for name, text in [("cube.obj", cube()), ("mixed.obj", mixed()), ("lines_points.obj", lines_points()),
                       ("sphere.obj", sphere())]:
        (HERE / name).write_text(text)
        print(f"wrote data/{name}")


if __name__ == "__main__":
    main()
