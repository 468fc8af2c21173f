"""Files that leave the program: ``.npz`` arrays plus a JSON sidecar, written atomically.

A user can load every file without this package (``numpy.load`` and ``json.load``). Writes go
to a temporary file in the same folder and are renamed into place, so an interrupted or failed
run never leaves a partial file and never damages one already written. :class:`OutputDir`
collects all files of one command and only moves them in when the command has succeeded.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from drake_mon import __version__
from drake_mon.util import interrupts
from drake_mon.util.errors import FileFormatError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _fsync_folder(folder) -> None:
    """Flushes a folder's entries (a rename into it) to disk."""
    fd = os.open(folder, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def publish(tmp, final) -> Path:
    """Moves a finished temporary file into place: ordinary permissions (0666 less the
    umask, not mkstemp's 0600), flushed to disk, renamed atomically, and the folder flushed
    after the rename (without that a crash right after it can lose the new entry on some
    filesystems)."""
    tmp, final = Path(tmp), Path(final)
    os.chmod(tmp, 0o666 & ~_umask())
    with open(tmp, "rb") as f:
        os.fsync(f.fileno())
    os.replace(tmp, final)
    _fsync_folder(final.parent)
    return final


def atomic_path(final) -> Path:
    """A new empty temporary file beside ``final`` (same folder, same suffix), for a writer
    that needs a file name (matplotlib, Meshcat, pyarrow); :func:`publish` then moves it into
    place. Every atomic write of the package goes through it, most by :func:`atomic_file`.

    Args:
        final: the path the finished file will have (its folder is made if missing).

    Returns:
        Path: the temporary file (hidden: ``.<stem>.<random><suffix>``).
    """
    final = Path(final)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + final.stem + ".", suffix=final.suffix,
                               dir=final.parent)
    os.close(fd)
    return Path(tmp)


def named(e: OSError, path) -> OSError:
    """``e`` (a failed write: a full disk, a file-size limit, a permission) as an OSError of
    the same kind that names ``path``, the file the user knows (not a hidden temporary one,
    nor none: ``write()`` fails without a file name)."""
    out = OSError(e.errno, e.strerror or " ".join(str(e).split()), str(path))
    out.__cause__ = e
    return out


@contextlib.contextmanager
def writing(path):
    """``with writing(path):`` a write straight to ``path`` (a figure saved into an
    :class:`OutputDir`'s stage) whose OSError is raised again naming ``path``."""
    try:
        yield Path(path)
    except OSError as e:
        raise named(e, path) from e


@contextlib.contextmanager
def atomic_file(final):
    """``with atomic_file(path) as tmp:`` write ``tmp`` (an :func:`atomic_path`); on success it
    is published as ``path`` (:func:`publish`), on any exception removed and ``path`` left as it
    was. An OSError (EFBIG, ENOSPC, EACCES …) is raised again naming ``path``
    (:func:`named`)."""
    final = Path(final)
    try:
        tmp = atomic_path(final)
    except OSError as e:
        raise named(e, final) from e
    try:
        yield tmp
        publish(tmp, final)
    except OSError as e:
        raise named(e, final) from e
    finally:
        tmp.unlink(missing_ok=True)


def write_npz(path, arrays: dict) -> Path:
    """Writes ``arrays`` to ``path`` (.npz, uncompressed) atomically."""
    path = Path(path)
    with atomic_file(path) as tmp, open(tmp, "wb") as f:
        np.savez(f, **{k: np.asarray(v) for k, v in arrays.items()})
    return path


def _jsonable(x):
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating,)):
        x = float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.bool_,)):
        return bool(x)
    if isinstance(x, float) and not np.isfinite(x):
        return None if np.isnan(x) else ("inf" if x > 0 else "-inf")
    return x


def write_json(path, data: dict) -> Path:
    """Writes ``data`` as indented JSON atomically; adds ``drake_mon_version``."""
    path = Path(path)
    data = dict(data)
    data.setdefault("drake_mon_version", __version__)
    text = json.dumps(_jsonable(data), indent=2, sort_keys=False, allow_nan=False) + "\n"
    with atomic_file(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def npz_sizes(path) -> dict:
    """name -> (shape, dtype) of every array of an .npz, read from the headers alone (nothing
    is decompressed or allocated)."""
    import zipfile

    out = {}
    with zipfile.ZipFile(path) as z:
        for info in z.infolist():
            if not info.filename.endswith(".npy"):
                continue
            with z.open(info) as f:
                version = np.lib.format.read_magic(f)
                read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                        else np.lib.format.read_array_header_2_0)
                shape, _, dtype = read(f)
            out[info.filename[:-4]] = (shape, dtype)
    return out


def read_npz(path, required=(), max_bytes: int | None = None) -> dict:
    """The arrays of an .npz file (no pickles).

    Args:
        path: the file.
        required: names that must be present.
        max_bytes: the most bytes all arrays together may take once loaded, checked from
            the headers before anything is read (a file of huge or highly compressed
            arrays is refused, not loaded).

    Raises:
        FileFormatError: naming the file (and the largest array when it is too large).
    """
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(str(path), "no such file")
    try:
        sizes = npz_sizes(path) if max_bytes is not None else {}
        total = sum(int(np.prod(shape, dtype=float)) * dtype.itemsize
                    for shape, dtype in sizes.values())
        if max_bytes is not None and total > max_bytes:
            name, (shape, _) = max(sizes.items(), key=lambda kv: np.prod(kv[1][0], dtype=float)
                                   * kv[1][1].itemsize)
            raise FileFormatError(f"{path}: {name}", f"the arrays would take {total / 1e6:.4g} "
                                  f"MB (at most {max_bytes / 1e6:g} MB), got shape {shape}")
        with np.load(path, allow_pickle=False) as f:
            arrays = {k: f[k] for k in f.files}
    except FileFormatError:
        raise
    except Exception as e:  # noqa: BLE001 - any unreadable file is a format error
        text = " ".join(str(e).split())
        raise FileFormatError(str(path), f"not a readable .npz file "
                              f"({text if len(text) <= 80 else text[:79] + '…'})") from None
    missing = [k for k in required if k not in arrays]
    if missing:
        raise FileFormatError(str(path), f"missing arrays {missing}")
    return arrays


def read_json(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FileFormatError(str(path), "no such file")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise FileFormatError(str(path), f"not valid JSON ({e})") from None


class OutputBusy(FileFormatError):
    """Another drake-mon command is writing the same output path."""


@contextlib.contextmanager
def output_lock(path):
    """Holds an exclusive lock on the output path ``path`` (a folder or a file, made or not)
    while a command computes and writes it: ``.<name>.lock`` beside it, locked with
    ``flock``. A second command on the same path is refused at once (:class:`OutputBusy`,
    naming the path) instead of mixing its files with the first's; the lock file is removed
    on the way out (a killed command leaves it unlocked, and the next one takes it over).
    """
    path = Path(path).absolute()
    lock_path = path.parent / f".{path.name}.lock"
    made = [p for p in path.parents if not p.exists()]  # removed again when left empty
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd = _lock(lock_path, path)
    except BaseException:
        _remove_empty(made)
        raise
    try:
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.unlink(lock_path)  # still locked: nobody can take the old file over meanwhile
        os.close(fd)
        _remove_empty(made)


def _remove_empty(folders) -> None:
    for folder in folders:  # innermost first
        with contextlib.suppress(OSError):
            folder.rmdir()


def _lock(lock_path: Path, path: Path) -> int:
    """The descriptor of ``lock_path``, locked (see :func:`output_lock`)."""
    while True:
        try:
            fd = os.open(lock_path, os.O_RDWR | os.O_CREAT, 0o666 & ~_umask())
        except OSError as e:
            raise named(e, lock_path) from e
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError as e:
            os.close(fd)
            if e.errno in (errno.EWOULDBLOCK, errno.EAGAIN, errno.EACCES):
                raise OutputBusy(str(path), "another drake-mon command is writing it (locked "
                                 f"by {lock_path.name}); wait for it or choose another "
                                 "output") from None
            raise named(e, lock_path) from e
        try:  # the file locked must still be the one at lock_path (another may have removed
            same = os.path.samestat(os.fstat(fd), os.stat(lock_path))  # it and made a new one)
        except FileNotFoundError:
            same = False
        if same:
            return fd
        os.close(fd)


class OutputDir:
    """Stages the files of one command and moves them into ``final`` only on success.

    ``with OutputDir(d) as out: write_npz(out / "plan.npz", ...)``: on an exception nothing
    reaches ``d`` (files already in ``d`` are untouched); on success each staged file replaces
    its namesake atomically.
    """

    def __init__(self, final):
        self.final = Path(final)
        self._stage = None

    def __enter__(self) -> Path:
        parent = self.final.resolve().parent
        parent.mkdir(parents=True, exist_ok=True)
        self._stage = Path(tempfile.mkdtemp(prefix=".drake_mon_stage_", dir=parent))
        return self._stage

    def __exit__(self, exc_type, exc, tb):
        try:
            if exc_type is None:
                interrupts.check()  # nothing is published after Ctrl-C, even if it was caught
                with interrupts.deferred():  # and a signal cannot split the moves
                    self._publish()
            elif issubclass(exc_type, OSError):  # a staged write failed: name the file
                raise self._named(exc) from exc
        finally:
            shutil.rmtree(self._stage, ignore_errors=True)
        return False

    def _publish(self) -> None:
        item = self.final
        try:
            self.final.mkdir(parents=True, exist_ok=True)
            for item in sorted(self._stage.iterdir()):
                if item.is_file():  # (figures are saved into the stage directly)
                    with open(item, "rb") as f:
                        os.fsync(f.fileno())
                os.replace(item, self.final / item.name)
            _fsync_folder(self.final)
        except OSError as e:
            raise named(e, self.final / Path(item).name if item != self.final
                        else self.final) from e

    def _named(self, e: OSError) -> OSError:
        """``e`` naming the file at ``final`` instead of its staged copy (or ``final`` when
        it names no file)."""
        if e.filename is None:
            return named(e, self.final)
        name, stage = str(e.filename), str(self._stage) + os.sep
        return named(e, self.final / name[len(stage):]) if name.startswith(stage) else e
