"""Pictures as bytes, and the pixel comparison of `render --compare`.

    encode(frames, kind, fps=12) -> bytes     one RGBA frame: a PNG; several: an animated PNG
                                              (kind "png") or GIF (kind "gif"), looping
    decode(data, source, png=False) -> uint8 (H, W, 4)   the first frame of a PNG/GIF/JPEG...
                                              (InputError; png=True: a PNG or "not a PNG image")
    compare(image, reference, tolerance=2) -> (report dict, diff RGBA)
        a pixel differs when any channel (RGBA) differs by more than `tolerance` of 255;
        report: {"pixels", "differing", "fraction", "max_channel_difference", "size", "reference_size"}
        diff: the reference faded to light grey, differing pixels magenta (images of different
        sizes: every pixel differs, the diff is all magenta at the image's size)
"""

from __future__ import annotations

import io

import numpy as np

from ...errors import InputError

DIFF_COLOR = np.array([255, 0, 255, 255], np.uint8)


def encode(frames, kind: str = "png", fps: float = 12.0) -> bytes:
    from PIL import Image

    images = [Image.fromarray(np.ascontiguousarray(f), "RGBA") for f in frames]
    buf = io.BytesIO()
    if len(images) == 1:
        images[0].save(buf, format="PNG", optimize=False, compress_level=6)
    elif kind == "gif":
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:],
                       duration=round(1000 / fps), loop=0, disposal=2)
    else:
        images[0].save(buf, format="PNG", save_all=True, append_images=images[1:],
                       duration=round(1000 / fps), loop=0)
    return buf.getvalue()


PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def decode(data: bytes, source: str, png: bool = False) -> np.ndarray:
    """png=True: only a PNG will do (render --compare's reference): anything else is "not a PNG image"."""
    from PIL import Image, UnidentifiedImageError

    if png and not bytes(data[:8]) == PNG_SIGNATURE:
        raise InputError("not a PNG image", source)
    try:
        with Image.open(io.BytesIO(data)) as im:
            return np.asarray(im.convert("RGBA"))
    except UnidentifiedImageError:
        # PIL's message names its file object ('<_io.BytesIO object at 0x...>'): the source is ours
        raise InputError("not an image this build can read", source) from None
    except (OSError, ValueError, SyntaxError) as exc:
        raise InputError(f"not an image this build can read ({_without_repr(exc)})", source) from None


def _without_repr(exc: BaseException) -> str:
    import re

    return re.sub(r"\s*<[^<>]* object at 0x[0-9a-fA-F]+>", "", str(exc)) or type(exc).__name__


def compare(image: np.ndarray, reference: np.ndarray, tolerance: int = 2):
    report = {"size": [int(image.shape[1]), int(image.shape[0])],
              "reference_size": [int(reference.shape[1]), int(reference.shape[0])]}
    n = int(image.shape[0] * image.shape[1])
    if image.shape != reference.shape:
        report.update(pixels=n, differing=n, fraction=1.0, max_channel_difference=255)
        return report, np.broadcast_to(DIFF_COLOR, image.shape).copy()
    delta = np.abs(image.astype(np.int16) - reference.astype(np.int16)).max(axis=2)
    differ = delta > tolerance
    grey = reference[..., :3].astype(np.float64) @ np.array([0.299, 0.587, 0.114])
    diff = np.empty_like(reference)
    diff[..., :3] = np.round(170 + grey[..., None] / 3).astype(np.uint8)
    diff[..., 3] = 255
    diff[differ] = DIFF_COLOR
    count = int(differ.sum())
    report.update(pixels=n, differing=count, fraction=count / n if n else 0.0,
                  max_channel_difference=int(delta.max()) if n else 0)
    return report, diff
