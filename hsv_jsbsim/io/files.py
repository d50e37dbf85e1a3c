"""Where the shipped data live, and how their TOML files are read.

The vehicles (``data/vehicles``), export grids (``data/grids``), studies (``data/studies``) and
the paper's reference numbers (``data/reference``) sit in the ``data/`` folder at the top of the
repository, beside the package; the committed JSBSim aircraft and scripts sit beside it in
``aircraft/`` and ``scripts/``.  Two layouts are found at run time:

* an editable install from a clone (``python -m pip install -e .``): the clone's own folders,
  ``<clone>/data``, ``<clone>/aircraft``, ``<clone>/scripts``;
* an installed wheel: the wheel ships the three folders inside the package, as
  ``hsv_jsbsim/_data`` (the ``data/`` contents), ``hsv_jsbsim/_data/aircraft`` and
  ``hsv_jsbsim/_data/scripts`` (``force-include`` in ``pyproject.toml``), found with
  :func:`importlib.resources.files`.

:data:`DATA_DIR` and :data:`RESOURCE_ROOT` (the folder holding ``aircraft/`` and ``scripts/``,
JSBSim's root directory for them) are the one place these locations are computed; every module
finds its files through :func:`data_path`, which raises a clear ``FileNotFoundError`` (one line at
the ``hsv`` command) when the folder is not there.

:func:`read_toml` (defined in :mod:`hsv_jsbsim.io.toml`, with the schema checks) is the one TOML
reader of the vehicle and grid files: a syntax error becomes an InputError naming the file.

Every output of the package is written through this module, in two steps:

* **before the work**, a preflight: :func:`check_output_path` (a file: its folder exists and
  takes a probe file, enough space is free for the estimated size when known),
  :func:`check_output_dir` (a folder: created if missing, then the same checks),
  :func:`check_figure_path` (an image: also a known suffix).  A failure is an InputError naming
  the folder, before anything is computed.
* **the write**: :func:`atomic_output` (a temporary name in the target folder, renamed into
  place on success, deleted on any failure or Ctrl-C: no partial file), and on it
  :func:`atomic_write_bytes`, :func:`atomic_write_text`, :func:`write_csv`, :func:`save_figure`.
  A write that still fails on the file system (the disk filled up meanwhile, it became
  read-only) raises :class:`OutputError` naming the file; :func:`write_or_rescue` then writes
  the result to a named file in the system's temporary folder instead and says where.

Output folders are made by :func:`make_output_dir`; inside :func:`removing_created_dirs_on_failure`
(the ``hsv`` command runs each command in one) a command that fails removes the folders it
created that are still empty.
"""

from __future__ import annotations

import errno
import importlib.resources
import os
import shutil
import tempfile
import time
import uuid
from contextlib import contextmanager, suppress
from pathlib import Path

from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.toml import read_toml

__all__ = [
    "DATA_DIR",
    "RESOURCE_ROOT",
    "data_path",
    "read_toml",
    "MIN_FREE_BYTES",
    "FIGURE_FORMATS",
    "OutputError",
    "free_bytes",
    "folder_fault",
    "check_writable_folder",
    "check_output_path",
    "check_figure_path",
    "check_output_dir",
    "make_output_dir",
    "removing_created_dirs_on_failure",
    "atomic_output",
    "atomic_write_bytes",
    "atomic_write_text",
    "write_csv",
    "save_figure",
    "rescue_path",
    "write_or_rescue",
]

#: The package folder (``.../hsv_jsbsim``) and the folder that holds it: the clone's top in an
#: editable install, ``site-packages`` in an installed wheel.
_PACKAGE_DIR = Path(__file__).resolve().parents[1]
_CLONE_DIR = _PACKAGE_DIR.parent


def _in_a_clone() -> bool:
    """True when the package runs from a source tree (editable install, or ``PYTHONPATH``): the
    folder holding the package has the repository's ``pyproject.toml`` and ``data/``."""
    return (_CLONE_DIR / "pyproject.toml").is_file() and (_CLONE_DIR / "data").is_dir()


def _installed_data_dir() -> Path:
    """``hsv_jsbsim/_data`` of an installed wheel, through :mod:`importlib.resources`.

    Wheels install as real files, so the resource is a real folder (JSBSim needs a directory
    path, not a traversable)."""
    data = importlib.resources.files("hsv_jsbsim") / "_data"
    if not isinstance(data, os.PathLike):  # a zipped install: no real folder to hand JSBSim
        raise FileNotFoundError(f"hsv_jsbsim's data {data!r} is not a folder on disk (install the wheel unzipped)")
    return Path(data)


#: The ``data/`` folder: ``<clone>/data`` from a clone, ``hsv_jsbsim/_data`` from a wheel.
DATA_DIR: Path = _CLONE_DIR / "data" if _in_a_clone() else _installed_data_dir()
#: The folder holding the committed JSBSim ``aircraft/`` and ``scripts/``: the clone's top from a
#: clone, ``hsv_jsbsim/_data`` from a wheel (which ships them as ``_data/aircraft`` and
#: ``_data/scripts``).
RESOURCE_ROOT: Path = _CLONE_DIR if _in_a_clone() else DATA_DIR


def data_path(*parts: str) -> Path:
    """``DATA_DIR / parts...``; ``FileNotFoundError`` with the fix if ``DATA_DIR`` is missing.

    Only the data folder itself is checked; whether the file exists is the caller's business
    (a caller may be looking for an optional file, or listing a folder).
    """
    if not DATA_DIR.is_dir():
        raise FileNotFoundError(
            f"the data folder {str(DATA_DIR)!r} is missing: hsv_jsbsim reads its vehicles, export grids "
            "and reference tables from the data/ folder of a clone of its repository (or the copy a wheel "
            "ships as hsv_jsbsim/_data); reinstall the wheel, or install from the clone with "
            "`python -m pip install -e .`"
        )
    return DATA_DIR.joinpath(*parts)


# ------------------------------------------------------------------------------------------
# Output: the preflight checks and the atomic writes every writer of the package goes through


#: Free space [bytes] an output folder must have when the size of the output is not known: one
#: file-system block (any non-empty file needs one).
MIN_FREE_BYTES = 4096
#: After a write failed without saying why (a library that hides the errno, e.g. netCDF4's
#: "NetCDF: HDF error"), a folder with less free space than this [bytes] is taken to be full.
FULL_DISK_BYTES = 16 * 2**20
#: Bytes the probe of :func:`folder_fault` writes.
_PROBE_BYTES = 64 * 2**10
#: errno values of a write that failed because of the file system, not the program: read-only,
#: full or over quota, no permission, file too large, the folder gone.
WRITE_ERRNOS = frozenset(
    {
        errno.EROFS,
        errno.ENOSPC,
        errno.EDQUOT,
        errno.EACCES,
        errno.EPERM,
        errno.EFBIG,
        errno.ENOENT,
        errno.ENOTDIR,
    }
)
#: The file types :func:`save_figure` writes (matplotlib's own list, without importing it).
FIGURE_FORMATS = ("png", "pdf", "svg", "svgz", "eps", "ps", "jpg", "jpeg", "tif", "tiff", "webp", "pgf")


class OutputError(OSError):
    """Writing an output failed on the file system (read-only, full, no permission, the folder
    gone).  ``errno`` is the file system's reason; the message names the file and says what
    became of the work.  The ``hsv`` command prints it as one line and exits with status 2."""

    def __init__(self, code: int, message: str, path=None):
        super().__init__(code, message)
        self.message = message
        self.path = None if path is None else Path(path)

    def __str__(self) -> str:
        return self.message


def _fmt_bytes(n: float) -> str:
    for unit in ("bytes", "KiB", "MiB", "GiB", "TiB"):
        if abs(n) < 1024 or unit == "TiB":
            return f"{n:.0f} {unit}" if unit == "bytes" else f"{n:.1f} {unit}"
        n /= 1024.0
    return f"{n:.1f} TiB"  # pragma: no cover - unreachable


def free_bytes(folder) -> int:
    """Bytes free for this user in the file system holding ``folder``."""
    return int(shutil.disk_usage(folder).free)


def _probe_name(folder: Path) -> tuple[int, str]:
    return tempfile.mkstemp(prefix=".hsv-probe-", suffix=".part", dir=folder)


def folder_fault(folder) -> int | None:
    """The errno of why a file cannot be written into ``folder`` now, or None if it can.

    Creates a probe file and writes :data:`_PROBE_BYTES` into it (then deletes it): EROFS,
    EACCES, ENOSPC, ENOENT ... as the file system says; ENOSPC also when less than
    :data:`FULL_DISK_BYTES` are left."""
    folder = Path(folder)
    try:
        fd, name = _probe_name(folder)
    except OSError as exc:
        return exc.errno or errno.EIO
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(bytes(_PROBE_BYTES))
            fh.flush()
    except OSError as exc:
        return exc.errno or errno.EIO
    finally:
        with suppress(OSError):
            os.unlink(name)
    if free_bytes(folder) < FULL_DISK_BYTES:
        return errno.ENOSPC
    return None


def check_writable_folder(folder, *, needed_bytes: int | None = None, what: str = "output folder") -> Path:
    """InputError unless a file can be created in the existing folder ``folder`` now (an empty
    probe file is created and deleted: a read-only file system or a missing permission shows)
    and its file system has at least ``needed_bytes`` (the output's estimated size, when known;
    at least :data:`MIN_FREE_BYTES`) free."""
    folder = Path(folder)
    try:
        fd, name = _probe_name(folder)
    except OSError as exc:
        raise InputError(f"cannot write into {what} {str(folder)!r}: {exc.strerror or exc}") from None
    os.close(fd)
    os.unlink(name)
    need = max(int(needed_bytes or 0), MIN_FREE_BYTES)
    free = free_bytes(folder)
    if free < need:
        size = "the output" if not needed_bytes else f"the output (about {_fmt_bytes(need)})"
        raise InputError(
            f"{what} {str(folder)!r} has {_fmt_bytes(free)} free, too little for {size}: free some space "
            "or choose another folder"
        )
    return folder


def _check_target(path) -> Path:
    """``Path(path)``; InputError if its folder does not exist or it names a folder."""
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise InputError(f"output folder {str(parent)!r} does not exist (for {str(path)!r})")
    if path.is_dir():
        raise InputError(f"output path {str(path)!r} is a folder, expected a file name")
    return path


def check_output_path(path, *, needed_bytes: int | None = None) -> Path:
    """The preflight of an output file, before the work: ``Path(path)``; InputError if its folder
    does not exist, it names a folder, the folder cannot be written (:func:`check_writable_folder`)
    or has less than ``needed_bytes`` free."""
    path = _check_target(path)
    check_writable_folder(path.parent, needed_bytes=needed_bytes)
    return path


def check_figure_path(path, *, needed_bytes: int | None = None) -> Path:
    """:func:`check_output_path` of an image file, whose suffix must be one of
    :data:`FIGURE_FORMATS`."""
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower()
    if fmt not in FIGURE_FORMATS:
        raise InputError(f"image file {str(path)!r} must end in one of: .{', .'.join(FIGURE_FORMATS)}")
    return check_output_path(path, needed_bytes=needed_bytes)


# folders made by make_output_dir inside each open removing_created_dirs_on_failure block
_created_dirs: list[list[Path]] = []


def make_output_dir(path) -> Path:
    """``mkdir -p path``.  The folders it creates are remembered: inside
    :func:`removing_created_dirs_on_failure` (the ``hsv`` command runs every command in one),
    those still empty are removed again when the block fails."""
    p = Path(path)
    missing = []
    q = p
    while not q.exists() and q != q.parent:
        missing.append(q)
        q = q.parent
    p.mkdir(parents=True, exist_ok=True)
    if _created_dirs:
        _created_dirs[-1].extend(missing)
    return p


@contextmanager
def removing_created_dirs_on_failure():
    """On an exception (an error, Ctrl-C) in the block, remove the folders
    :func:`make_output_dir` created in it that are still empty: a refused or interrupted command
    leaves no empty output folder behind."""
    created: list[Path] = []
    _created_dirs.append(created)
    try:
        yield created
    except BaseException:
        for d in sorted(set(created), key=lambda p: len(p.parts), reverse=True):
            with suppress(OSError):  # not empty (it holds finished work), or gone
                d.rmdir()
        raise
    finally:
        _created_dirs.remove(created)


def check_output_dir(path, *, needed_bytes: int | None = None, option: str = "--out") -> Path:
    """The preflight of an output folder, before the work: created (with its parents) if
    missing, then :func:`check_writable_folder`; InputError if it exists and is not a folder or
    cannot be created or written."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise InputError(f"{option} {str(p)!r} exists and is not a folder")
    try:
        make_output_dir(p)
    except OSError as exc:
        raise InputError(f"cannot create the {option} folder {str(p)!r}: {exc.strerror or exc}") from None
    return check_writable_folder(p, needed_bytes=needed_bytes, what=f"{option} folder")


def _write_failure(exc: BaseException, path: Path) -> OutputError | None:
    """The :class:`OutputError` an exception raised while writing ``path`` stands for, or None
    when it is not the file system's doing (a bug, bad input).  The file system is asked
    (:func:`folder_fault`) while the temporary still holds its space, so that a full disk shows
    even when the writer's library reports something else ("NetCDF: HDF error", "Permission
    denied")."""
    if isinstance(exc, (InputError, OutputError)) or not isinstance(exc, Exception):
        return None
    code = folder_fault(path.parent)
    if code is None and isinstance(exc, OSError) and exc.errno in WRITE_ERRNOS:
        code = exc.errno
    if code is None:
        return None
    return OutputError(code, f"could not write {str(path)!r}: {os.strerror(code)} (no partial file left)", path)


@contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path`` (``.<name>.<pid>.<hex>.part``); rename it onto
    ``path`` only if the block succeeds, delete it otherwise.

    A failure that is the file system's (read-only, full, permission: see :func:`_write_failure`)
    is raised as :class:`OutputError` naming ``path``; anything else, Ctrl-C included, is
    re-raised as it is.  Either way no partial file is left."""
    path = _check_target(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.part")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as exc:
        failure = _write_failure(exc, path)
        with suppress(OSError):
            os.unlink(tmp)
        if failure is not None:
            raise failure from exc
        raise


def atomic_write_bytes(path, data: bytes, *, fsync: bool = False) -> Path:
    """Write ``data`` to ``path`` through :func:`atomic_output`; ``fsync=True`` flushes the file
    to the disk before the rename (for stores that must survive a power cut)."""
    with atomic_output(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)
        if fsync:
            fh.flush()
            os.fsync(fh.fileno())
    return Path(path)


def atomic_write_text(path, text: str, *, fsync: bool = False) -> Path:
    """:func:`atomic_write_bytes` of ``text`` encoded as UTF-8."""
    return atomic_write_bytes(path, text.encode("utf-8"), fsync=fsync)


def write_csv(frame, path, **to_csv_kwargs) -> Path:
    """``frame.to_csv(path, index=False, **to_csv_kwargs)`` through :func:`atomic_write_text`."""
    to_csv_kwargs.setdefault("index", False)
    to_csv_kwargs.setdefault("lineterminator", "\n")
    return atomic_write_text(path, frame.to_csv(**to_csv_kwargs))


def save_figure(fig, path, **savefig_kwargs) -> Path:
    """``fig.savefig(path, **savefig_kwargs)`` through :func:`atomic_output` (the file type from
    the suffix, one of :data:`FIGURE_FORMATS`)."""
    path = Path(path)
    fmt = savefig_kwargs.pop("format", None) or path.suffix.lstrip(".").lower()
    if fmt not in FIGURE_FORMATS:
        raise InputError(f"image file {str(path)!r} must end in one of: .{', .'.join(FIGURE_FORMATS)}")
    with atomic_output(path) as tmp:
        fig.savefig(tmp, format=fmt, **savefig_kwargs)
    return path


def rescue_path(path, label: str) -> Path:
    """Where :func:`write_or_rescue` puts what could not be written to ``path``: the system's
    temporary folder (:func:`tempfile.gettempdir`, ``$TMPDIR``), as
    ``hsv-rescue-<label>-<date>-<time>-<pid>-<name>``."""
    stamp = time.strftime("%Y%m%d-%H%M%S")
    return Path(tempfile.gettempdir()) / f"hsv-rescue-{label}-{stamp}-{os.getpid()}-{Path(path).name}"


def write_or_rescue(write, path, *, label: str, what: str = "the result") -> Path:
    """``write(path)``; if that fails on the file system, ``write(rescue_path(path, label))`` so
    that computed work is not lost, then raise :class:`OutputError` naming where it went.

    ``write`` is a callable taking a path.  A failure counts as the file system's when it is an
    :class:`OutputError`, an OSError of :data:`WRITE_ERRNOS`, or an InputError raised because
    the output's folder has gone.  Returns ``path`` when the first write succeeds."""
    path = Path(path)
    try:
        write(path)
        return path
    except (OSError, InputError) as exc:
        if isinstance(exc, InputError) and path.parent.is_dir():
            raise
        if isinstance(exc, OSError) and not isinstance(exc, OutputError) and exc.errno not in WRITE_ERRNOS:
            raise
        code = exc.errno if isinstance(exc, OSError) and exc.errno else errno.ENOENT
        reason = os.strerror(code)
    rescue = rescue_path(path, label)
    try:
        write(rescue)
    except (OSError, InputError) as exc2:
        raise OutputError(
            code,
            f"could not write {str(path)!r} ({reason}), nor the rescue copy {str(rescue)!r} ({exc2}): "
            f"{what} printed above is all that is left",
            path,
        ) from None
    raise OutputError(code, f"could not write {str(path)!r} ({reason}); {what} was saved to {str(rescue)!r}", path)
