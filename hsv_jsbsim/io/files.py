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
reader of the vehicle and grid files: a syntax error becomes an InputError naming the file.  :func:`check_output_path`
and :func:`atomic_output` are the one way the package writes an output file: the folder is checked
first (an InputError naming it), and the file appears only when complete (a temporary name in
the target folder, renamed into place).
"""

from __future__ import annotations

import importlib.resources
import os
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
    "check_output_path",
    "atomic_output",
    "atomic_write_bytes",
    "atomic_write_text",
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


def check_output_path(path) -> Path:
    """``Path(path)``; InputError if its folder does not exist or it names a folder."""
    path = Path(path)
    parent = path.parent
    if not parent.is_dir():
        raise InputError(f"output folder {str(parent)!r} does not exist (for {str(path)!r})")
    if path.is_dir():
        raise InputError(f"output path {str(path)!r} is a folder, expected a file name")
    return path


@contextmanager
def atomic_output(path):
    """Yield a temporary path beside ``path`` (checked by :func:`check_output_path`); rename it
    onto ``path`` only if the block succeeds, delete it otherwise."""
    path = check_output_path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{uuid.uuid4().hex[:8]}.part")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        with suppress(FileNotFoundError):
            os.unlink(tmp)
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
