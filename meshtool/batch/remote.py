"""Inputs and outputs that are fsspec URLs, so workers on other machines can reach them.

`file://` URLs are used as local paths (written atomically by meshtool.output like any path).
Any other URL (memory://, s3://, gs://...) is staged: the input is copied into a temporary file
beside the worker, the command runs on it, and an output written locally is uploaded whole only
when the command wrote it (so a failed or killed item never leaves a half-written object).
"""

from __future__ import annotations

import contextlib
import os
import posixpath
import shutil
import tempfile

from .items import is_url


def local_path(url: str) -> str | None:
    """The local path of a file:// URL (or of a plain path); None for a remote URL."""
    if not is_url(url):
        return url
    if url.startswith("file://"):
        return url[len("file://"):]
    return None


def _replace(args, old, new):
    return [a.replace(old, new) for a in args]


@contextlib.contextmanager
def staged(job: dict):
    """The job's args with its URL input and output replaced by local files; uploads the output."""
    args = list(job["args"])
    path, output = job.get("path"), job.get("output")
    if output:
        make_output_dir(output)
    urls = [u for u in (path, output) if u and is_url(u)]
    if not urls:
        yield args
        return
    import fsspec

    tmp = tempfile.mkdtemp(prefix="meshtool-batch-stage-")
    upload = None
    try:
        if path and is_url(path):
            local = local_path(path)
            if local is None:
                local = os.path.join(tmp, "in", posixpath.basename(path) or "input.obj")
                os.makedirs(os.path.dirname(local))
                try:
                    with fsspec.open(path, "rb") as src, open(local, "wb") as dst:
                        shutil.copyfileobj(src, dst)
                except FileNotFoundError:
                    local = path   # the command names the missing file, exit 3
            args = _replace(args, path, local)
        if output and is_url(output):
            local = local_path(output)
            if local is None:
                local = os.path.join(tmp, "out", posixpath.basename(output) or "output.obj")
                os.makedirs(os.path.dirname(local))
                upload = (local, output)
            args = _replace(args, output, local)
        yield args
        if upload and os.path.exists(upload[0]):
            fs, target = fsspec.core.url_to_fs(upload[1])
            fs.put_file(upload[0], target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def make_output_dir(output: str) -> None:
    """Create the directory an item's output goes into (a local path or a URL)."""
    local = local_path(output)
    if local is not None:
        parent = os.path.dirname(os.path.abspath(local))
        os.makedirs(parent, exist_ok=True)
        return
    import fsspec

    fs, target = fsspec.core.url_to_fs(output)
    fs.makedirs(posixpath.dirname(target), exist_ok=True)


def mtime(path: str) -> float | None:
    """Modification time of a local path or URL, None when it does not exist (or is unknown)."""
    local = local_path(path)
    try:
        if local is not None:
            return os.stat(local).st_mtime
        import fsspec

        fs, target = fsspec.core.url_to_fs(path)
        value = fs.modified(target)
        return value.timestamp()
    except (OSError, NotImplementedError, ValueError):
        return None
