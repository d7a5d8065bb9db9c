"""The MTL fixtures of tests/test_mtl.py and tests/test_package.py: python data/mtl/make_mtl_data.py

    textured.obj        a unit cube in 3 materials, `mtllib my materials.mtl` (a blank in the name)
    my materials.mtl    wood: options (-s -o -bm -clamp) and a texture name with a blank;
                        metal: the PBR keys (Pr Pm Ps Pc Pcr aniso anisor, map_Pr, norm);
                        blender: a `C:\\...` absolute path (found by its file name beside the MTL),
                        a backslash path, a texture that does not exist
    textures/oak wood.png, textures/bump map.png, checker.png   1x1 PNG files
    broken.obj, broken.mtl    an MTL with `Kd 0.5 x 0.5` on line 3
"""

import struct
import zlib
from pathlib import Path

HERE = Path(__file__).resolve().parent

CUBE = """\
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
vt 0 0
vt 1 0
vt 1 1
vt 0 1
"""
FACES = ["f 1/1 4/4 3/3 2/2", "f 5/1 6/2 7/3 8/4", "f 1/1 2/2 6/3 5/4", "f 2/1 3/2 7/3 6/4",
         "f 3/1 4/2 8/3 7/4", "f 4/1 1/2 5/3 8/4"]

TEXTURED_OBJ = ("# a unit cube in three materials; its MTL file has a blank in its name\n"
                "mtllib my materials.mtl\n" + CUBE
                + "usemtl wood\n" + "\n".join(FACES[:2]) + "\nusemtl metal\n" + "\n".join(FACES[2:4])
                + "\nusemtl blender\n" + "\n".join(FACES[4:]) + "\n")

MATERIALS_MTL = """\
# wood: texture options and a file name with a blank
newmtl wood
Ka 0.1 0.1 0.1
Kd 0.6 0.4 0.2
Ks 0.05 0.05 0.05
Ns 12.5
Ni 1.45
d 1
illum 2
map_Kd -s 1 1 1 -o 0 0 0 -bm 0.5 -clamp on textures/oak wood.png

# metal: the PBR extension
newmtl metal
Kd 0.9 0.9 0.9
Ke 0 0 0
Pr 0.25
Pm 1
Ps 0.1
Pc 0.5
Pcr 0.03
aniso 0.2
anisor 0.7
map_Pr textures/oak wood.png
norm -bm 2 textures/bump map.png

# blender: an export from a Windows machine
newmtl blender
Kd 0.8 0.8 0.8
Tr 0.25
map_Kd C:\\Users\\artist\\Desktop\\checker.png
bump textures\\bump map.png
map_Ks missing spec.png
"""

BROKEN_OBJ = "mtllib broken.mtl\n" + CUBE + "usemtl red\n" + "\n".join(FACES) + "\n"
BROKEN_MTL = "newmtl red\nKa 0 0 0\nKd 0.5 x 0.5\n"


def png(rgb: tuple[int, int, int]) -> bytes:
    """A 1x1 RGB PNG."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(bytes([0, *rgb])))
            + chunk(b"IEND", b""))


def main():
    (HERE / "textures").mkdir(exist_ok=True)
    (HERE / "textured.obj").write_text(TEXTURED_OBJ)
    (HERE / "my materials.mtl").write_text(MATERIALS_MTL)
    (HERE / "textures" / "oak wood.png").write_bytes(png((150, 100, 50)))
    (HERE / "textures" / "bump map.png").write_bytes(png((128, 128, 255)))
    (HERE / "checker.png").write_bytes(png((255, 255, 255)))
    (HERE / "broken.obj").write_text(BROKEN_OBJ)
    (HERE / "broken.mtl").write_text(BROKEN_MTL)


if __name__ == "__main__":
    main()
