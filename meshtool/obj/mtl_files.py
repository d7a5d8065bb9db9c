"""Where an OBJ's MTL files and textures are, and keeping `mtllib` working when an OBJ moves.

    find_file(name, base_dir) -> str | None        a file an mtllib or texture statement names
    mtllib_files(name, base_dir) -> [str]           the file names of one `mtllib` entry
    load_libraries(mesh, obj_path) -> [LibraryFile] every mtllib file, found/read/parsed or why not
    relocate_mtllibs(mesh, source, output) -> Mesh  mtllib rewritten relative to the output's dir

Look-up rules (the MTL spec: mtllib relative to the OBJ, textures relative to the MTL; the lint
rules use the OBJ's directory for both, which is the same directory for every exporter we know):
- backslashes are separators (`textures\\wood.png` is `textures/wood.png`), on every system;
- a relative name is joined to base_dir; `/abs/wood.png` is used as is;
- an absolute name that is not there (`C:\\Users\\me\\wood.png` from another machine, or a
  `/home/...` path) is also looked for by its file name in base_dir, as Blender does.
- `mtllib a.mtl b.mtl`: the OBJ reader keeps one name, `a.mtl b.mtl`; when no file has that
  name and every blank-separated word ends in .mtl, the words are the files (the spec lists
  several files on one line).
"""

from __future__ import annotations

import copy
import os
import posixpath
import re
import stat
from dataclasses import dataclass

from ..errors import InputError, warn
from .mtl import MaterialLibrary, parse_mtl

_DRIVE = re.compile(r"^[A-Za-z]:/")


def normalize(name: str) -> str:
    """Forward slashes: `C:\\art\\wood.png` -> `C:/art/wood.png`."""
    return name.replace("\\", "/")


def is_absolute(name: str) -> bool:
    """`/x`, `\\x`, `C:\\x` or `C:/x`: a path that names one machine's file system."""
    n = normalize(name)
    return n.startswith("/") or bool(_DRIVE.match(n))


def find_file(name: str, base_dir: str) -> str | None:
    """The path of the file `name` means, looked up from base_dir (see the module rules), or None."""
    n = normalize(name)
    candidates = []
    if n.startswith("/") or (os.name == "nt" and _DRIVE.match(n)):
        candidates.append(n)
    elif not _DRIVE.match(n):
        candidates.append(os.path.join(base_dir, n))
    if is_absolute(n):
        candidates.append(os.path.join(base_dir, posixpath.basename(n)))
    return next((c for c in candidates if os.path.isfile(c)), None)


def mtllib_files(name: str, base_dir: str) -> list[str]:
    """The MTL file names one `mtllib` entry names (one, or several blank-separated ones)."""
    words = name.split()
    if len(words) > 1 and find_file(name, base_dir) is None \
            and all(w.lower().endswith(".mtl") for w in words):
        return words
    return [name]


@dataclass
class LibraryFile:
    """One MTL file of a mesh: name (as the mtllib names it), path (found, else None), library
    (parsed, else None) and error (why not: "not found", or the reader's located message)."""

    name: str
    path: str | None
    library: MaterialLibrary | None
    error: str | None = None


def obj_directory(obj_path: str | None) -> str:
    """The directory names in an OBJ are relative to; the current one for standard input."""
    if obj_path in (None, "-", "<stdin>"):
        return os.getcwd()
    return os.path.dirname(os.path.abspath(obj_path))


def load_libraries(mesh, obj_path: str | None) -> list[LibraryFile]:
    """Every MTL file of mesh.mtllibs, found relative to the OBJ at obj_path and parsed; a file
    that is missing or does not parse is listed with its error (nothing is raised)."""
    base = obj_directory(obj_path)
    here = "" if obj_path in (None, "-", "<stdin>") else os.path.dirname(obj_path)
    found = []
    for entry in mesh.mtllibs:
        for name in mtllib_files(entry, base):
            path = find_file(name, base)
            if path is None:
                found.append(LibraryFile(name, None, None, "not found"))
                continue
            shown = os.path.join(here, normalize(name)) if not is_absolute(name) else path
            try:
                with open(path, "rb") as fh:
                    data = fh.read()
                found.append(LibraryFile(name, path, parse_mtl(data, shown)))
            except InputError as exc:
                found.append(LibraryFile(name, path, None, str(exc)))
            except OSError as exc:
                found.append(LibraryFile(name, path, None, exc.strerror or str(exc)))
    return found


def relative_name(path: str, directory: str) -> str:
    """`path` relative to `directory` with forward slashes (absolute if there is no relative path,
    e.g. another Windows drive)."""
    try:
        rel = os.path.relpath(os.path.abspath(path), os.path.abspath(directory))
    except ValueError:
        rel = os.path.abspath(path)
    return rel.replace(os.sep, "/")


def relocate_mtllibs(mesh, source, output):
    """`mesh` with each mtllib that is found beside `source` (a path, or several for commands with
    more inputs) rewritten relative to the directory of `output`, so that the written OBJ still
    finds its MTL files. Unchanged: an absolute name, an mtllib not found (it did not work before
    either), standard input or output, an output that is not a regular file, or an output in the
    source's own directory. A rewritten name with a blank gets a warning (other readers split
    mtllib at blanks). Returns `mesh` itself when nothing changes, else a shallow copy."""
    sources = [source] if isinstance(source, (str, os.PathLike)) else list(source or ())
    sources = [os.fspath(s) for s in sources if s not in (None, "-")]
    if not mesh.mtllibs or not sources or output in (None, "-") or not _regular_or_new(output):
        return mesh
    out_dir = os.path.dirname(os.path.abspath(output))
    names = [_relocated(name, sources, out_dir) for name in mesh.mtllibs]
    if names == list(mesh.mtllibs):
        return mesh
    result = copy.copy(mesh)
    result.mtllibs = names
    return result


def _regular_or_new(path) -> bool:
    try:
        return stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        return True


def _relocated(name: str, sources: list[str], out_dir: str) -> str:
    for src in sources:
        src_dir = obj_directory(src)
        words = mtllib_files(name, src_dir)
        paths = [find_file(w, src_dir) for w in words]
        if None in paths:
            continue
        if all(normalize(w) == p for w, p in zip(words, paths, strict=True)) \
                or os.path.realpath(src_dir) == os.path.realpath(out_dir):
            return name
        new = " ".join(relative_name(p, out_dir) for p in paths)
        if " " in new and len(new.split()) != len(words):
            warn(f"mtllib '{name}' is written as '{new}': it has a blank, which some readers "
                 "take as two file names")
        return new
    return name
