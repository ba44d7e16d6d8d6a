"""Output folders and files that never destroy anything.

- A command's output folder is checked before any work (`prepare`): it may not hold an
  input, a symlink on its path or inside it is an error (never followed), an existing
  non-empty folder gets a new numbered sibling (`run-2`, `run-3`, ...) unless the
  command was given `--force`, and it must be writable.
- Every file is written under a temporary name beside its final one and renamed into
  place when complete (`atomic`), so an interrupted or failed write never leaves a half
  file where a good one was, and a rerun never mixes its files with an older run's.
- A run name (`--name`) is one plain path component: it cannot leave `runs/`.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import tempfile
from pathlib import Path

from rascal_nav.errors import RascalError


class OutputError(RascalError):
    """An output folder or file that cannot be written safely; the message says which
    and why."""


def _symlink_on(path: Path) -> Path | None:
    """The first symlink among `path` and its existing parents, or None."""
    for p in [path, *path.parents]:
        if p.is_symlink():
            return p
    return None


def check_name(name: str) -> str:
    """A run name: one plain path component (letters, digits, . _ -; not . or ..)."""
    if not re.fullmatch(r"[A-Za-z0-9_.-]+", name or "") or name in (".", ".."):
        raise OutputError(
            f"--name {name!r}: a run name is one plain word (letters, digits, '.', '_', '-'); "
            "it cannot leave runs/"
        )
    return name


def numbered(folder: Path) -> Path:
    """`folder` itself when free, else the first free `folder-N` beside it."""
    if not folder.exists() or (folder.is_dir() and not any(folder.iterdir())):
        return folder
    for k in range(2, 10_000):
        candidate = folder.with_name(f"{folder.name}-{k}")
        if not candidate.exists():
            return candidate
    raise OutputError(f"{folder}: no free numbered sibling up to {folder.name}-9999")


def prepare(folder, *, inputs=(), writes=None, force: bool = False, resume: bool = False) -> Path:
    """The folder to write into, made and checked before any work starts.

    `inputs`: files the command reads; `writes`: the names it writes there (None: any
    name). An input that one of them would replace is refused. `force`: write into an
    existing folder, each file replaced whole. `resume`: an existing folder is the one
    to carry on in (rascal evaluate)."""
    folder = Path(folder)
    link = _symlink_on(folder.absolute())
    if link is not None:
        raise OutputError(f"{folder}: {link} is a symlink; outputs never follow one")
    if folder.exists() and not folder.is_dir():
        raise OutputError(f"{folder}: exists and is not a folder")
    if not (force or resume):
        chosen = numbered(folder)
        if chosen != folder:
            print(f"rascal: {folder} exists; writing to {chosen} (--force writes into it)")
        folder = chosen
    if folder.exists():
        for entry in folder.iterdir():
            if entry.is_symlink():
                raise OutputError(f"{entry}: a symlink in the output folder; never followed")
    resolved = folder.resolve()
    for source in inputs:
        if not Path(source).exists():
            continue  # its reader says so
        source = Path(source).resolve()
        inside = source == resolved or source.parent == resolved
        if inside and (writes is None or source.name in writes or source == resolved):
            raise OutputError(
                f"{folder}: writing there would replace the input {source}; choose another "
                "--out (an output never writes over an input)"
            )
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".write-check-"):
            pass
    except OSError as e:
        raise OutputError(f"{folder}: not writable: {e.strerror or e}") from None
    return folder


@contextlib.contextmanager
def atomic(path):
    """Yields a temporary path beside `path` (same suffix); renamed onto `path` when the
    block ends without an error, removed when it raises. A symlink at `path` is an error."""
    path = Path(path)
    if path.is_symlink():
        raise OutputError(f"{path}: is a symlink; outputs never follow one")
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}-", suffix=path.suffix)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        # mkstemp makes the file private; the output gets the usual mode (umask applied).
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path, text: str) -> None:
    """`text` to `path`, whole or not at all."""
    with atomic(path) as tmp:
        try:
            tmp.write_text(text)
        except OSError as e:
            raise OutputError(f"{path}: {disk_message(e)}") from None


def strict(value):
    """`value` as strict JSON data: NaN and infinities become null (JSON has neither),
    numpy scalars and arrays plain numbers and lists, tuples lists."""
    import math

    import numpy as np

    if isinstance(value, dict):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [strict(v) for v in value]
    if isinstance(value, np.ndarray):
        return strict(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def json_text(value, indent=1) -> str:
    """Strict JSON (never NaN, Infinity or a sentinel for "no value": null)."""
    import json

    return json.dumps(strict(value), indent=indent, allow_nan=False) + "\n"


def write_json(path, value) -> None:
    """`value` as strict JSON to `path`, whole or not at all."""
    write_text(path, json_text(value))


def disk_message(e: OSError) -> str:
    if e.errno == errno.ENOSPC:
        return "the disk is full"
    return e.strerror or str(e)
