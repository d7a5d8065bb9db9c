"""The container of a glTF file: a GLB's header and chunks (JSON, then BIN), or a .gltf's JSON
text, each bounds-checked; a chunk length off the 4-byte rule other writers produce is read with a
warning.

    parse_container(data, source) -> (JSON document, GLB binary chunk or None)
"""

from __future__ import annotations

import json
import struct

import numpy as np

from ..errors import InputError, warn


def parse_container(data: bytes, source: str) -> tuple[dict, bytes | None]:
    """(JSON document, GLB binary chunk or None)."""
    if data[:4] != b"glTF":
        return _json(data, source, 0), None
    if len(data) < 20:
        raise InputError(f"byte {len(data)}: GLB header truncated (needs 20 bytes)", source)
    _, version, length = struct.unpack_from("<III", data, 0)
    if version != 2:
        raise InputError(f"byte 4: GLB version {version} (only 2 is read)", source)
    if length > len(data):
        raise InputError(f"byte 8: GLB length {length} past the end of the file ({len(data)} bytes)",
                         source)
    doc, binary, pos = None, None, 12
    while pos < length:
        if pos + 8 > length:
            raise InputError(f"byte {pos}: GLB chunk header truncated", source)
        size, kind = struct.unpack_from("<II", data, pos)
        if pos + 8 + size > length:
            raise InputError(f"byte {pos}: GLB chunk of {size} bytes past the end of the file "
                             f"({length} bytes)", source)
        body = memoryview(data)[pos + 8:pos + 8 + size]
        if doc is None:
            if kind != 0x4E4F534A:
                raise InputError(f"byte {pos}: the first GLB chunk is not JSON", source)
            doc = _json(body, source, pos + 8)
        elif kind == 0x004E4942 and binary is None:
            binary = body
        pos = _next_chunk(data, pos, size, length, source)
    if doc is None:
        raise InputError("byte 12: GLB without a JSON chunk", source)
    return doc, binary


_CHUNK_KINDS = (0x4E4F534A, 0x004E4942)   # JSON, BIN


def _next_chunk(data, pos: int, size: int, length: int, source: str) -> int:
    """Where the chunk after the one at `pos` (of `size` bytes) starts. The GLB spec pads every
    chunk to a multiple of 4 bytes and counts the padding in its length; other writers give a
    length that is not a multiple of 4, with the padding after it or without any. Both are read,
    with a warning: the next chunk is where a chunk header is (the padded place if both are)."""
    end = pos + 8 + size
    if size % 4 == 0 or end >= length:
        return end
    padded = end + (-size) % 4
    unpadded = _chunk_at(data, end, length) and not _chunk_at(data, padded, length)
    warn(f"GLB: the chunk at byte {pos} is {size} bytes, not a multiple of 4 as the GLB spec asks"
         f" ({'no padding follows' if unpadded else 'read with the padding after it'})")
    return end if unpadded else min(padded, length)


def _chunk_at(data, pos: int, length: int) -> bool:
    """A chunk header of a known kind whose body ends inside the file starts at `pos`."""
    if pos + 8 > length:
        return False
    size, kind = struct.unpack_from("<II", data, pos)
    return kind in _CHUNK_KINDS and pos + 8 + size <= length


def _json(text: bytes, source: str, base: int) -> dict:
    try:
        doc = json.loads(bytes(text).decode("utf-8"))
    except RecursionError:
        raise InputError(f"byte {base + _too_deep(bytes(text))}: JSON nested too deeply", source) from None
    except UnicodeDecodeError as exc:
        raise InputError(f"byte {base + exc.start}: JSON is not UTF-8 text", source) from None
    except json.JSONDecodeError as exc:
        where = f"byte {base + exc.pos}" if base else f"line {exc.lineno}"
        raise InputError(f"{where}: JSON: {exc.msg}", source) from None
    if not isinstance(doc, dict):
        raise InputError("glTF: the JSON is not an object", source)
    return doc


def _too_deep(text: bytes, most: int = 256) -> int:
    """The offset of the first bracket deeper than `most` levels (strings skipped): where a JSON
    too deeply nested for the parser is (only looked for when the parser gave up)."""
    import re

    blanked = re.sub(rb'"(?:[^"\\]|\\.)*"', lambda m: b"_" * len(m.group()), text)
    codes = np.frombuffer(blanked, np.uint8)
    step = np.isin(codes, (ord("["), ord("{"))).astype(np.int64) - np.isin(codes, (ord("]"), ord("}")))
    deep = np.flatnonzero(np.cumsum(step) > most)
    return int(deep[0]) if len(deep) else 0
