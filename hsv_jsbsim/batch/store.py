"""The Monte Carlo results store: a Parquet dataset of atomic part files.

Layout of a results folder ``DIR``::

    DIR/manifest.json         study fingerprint, canonical study, package version, columns
    DIR/study.toml            the study file as given
    DIR/results/part-*.parquet   one row per finished run (a part holds one or more rows)
    DIR/histories/run-<id>.parquet   time histories, only when the study saves them

Every file is written by :func:`hsv_jsbsim.io.files.atomic_write_bytes` with ``fsync=True``: a
hidden temporary name in the same folder, flushed to disk and then renamed (``os.replace``,
atomic on POSIX), so a reader never sees half a file and a process killed at any moment
(``kill -9``) leaves only complete parts plus perhaps a hidden temporary that the next
:class:`ResultStore` open deletes.  A run's history is renamed into place before
the part holding its row, so a stored row always has its history.  Each run is written once:
:func:`hsv_jsbsim.batch.runner.run_study` submits only the ids not yet stored (``--resume``), and
:meth:`ResultStore.write_rows` refuses an id that is already stored.
"""

from __future__ import annotations

import fcntl
import functools
import hashlib
import importlib.util
import json
import os
import time
import uuid
import warnings
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from hsv_jsbsim import __version__
from hsv_jsbsim.batch.study import INPUTS, Study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_write_bytes
from hsv_jsbsim.io.jsonsafe import to_jsonable

MANIFEST = "manifest.json"
STUDY_COPY = "study.toml"
RESULTS = "results"
HISTORIES = "histories"
LOCK = ".lock"

#: Output columns after the sampled inputs, with their Arrow types and meaning.
OUTPUT_COLUMNS: dict[str, tuple[pa.DataType, str]] = {
    "k_jsbsim": (
        pa.float64(),
        "growth rate of beta from the JSBSim run [log10/s] (growth.growth_rate on the time history)",
    ),
    "k_mathieu": (
        pa.float64(),
        "1-DOF Mathieu/Floquet growth rate for the same condition "
        "[log10/s] (mathieu.growth_rate of fluctuation.mathieu_coefficients)",
    ),
    "k_lateral": (
        pa.float64(),
        "4-state lateral Floquet model growth rate [log10/s] "
        "(lateral.linear_model(...).growth_rate); NaN where not available",
    ),
    "k_jsbsim_ci_lo": (
        pa.float64(),
        "lower end of the 95 % interval of k_jsbsim [log10/s] (growth.estimate_growth; NaN when none can be formed)",
    ),
    "k_jsbsim_ci_hi": (pa.float64(), "upper end of the 95 % interval of k_jsbsim [log10/s]"),
    "k_jsbsim_verdict": (
        pa.string(),
        "growing, decaying, neutral or undetermined: decided from the interval of k_jsbsim (growth.estimate_growth)",
    ),
    "k_lateral_unforced": (
        pa.float64(),
        "largest real part of the unforced eigenvalues of the "
        "4-state lateral model at the run's trim / ln 10 [log10/s]",
    ),
    "mechanism": (
        pa.string(),
        "the run's mechanism (stability.mechanism.run_mechanism): "
        "mechanism_linear overridden by the run's own departure "
        "(diverged) and control saturation (saturated_share)",
    ),
    "mechanism_linear": (
        pa.string(),
        "stability.mechanism.linear_mechanism of the 4-state "
        "lateral model at the run's trim: unforced eigenvalues and "
        "forced Floquet k (k_lateral; k_mathieu for broadband and "
        "multi-sine)",
    ),
    "mechanism_paper": (
        pa.string(),
        "stability.mechanism.paper_mechanism of the 1-DOF form "
        "(a, k_mathieu): static_divergence where a < 0 (the "
        "-alpha0 L_beta / Ix term at the trim alpha)",
    ),
    "saturated_share": (
        pa.float64(),
        "share of the recorded samples with any control surface at a deflection stop [0..1] (NaN: surfaces not known)",
    ),
    "saturation_amplitude_deg": (
        pa.float64(),
        "|beta| level of the trailing saturation plateau that growth.estimate_growth found [deg] (NaN: none)",
    ),
    "resonance_bounded": (
        pa.bool_(),
        "for a parametric_resonance run: True when beta grew then "
        "stayed on a plateau (bounded oscillation), False when it "
        "diverged or grew to the end; null otherwise",
    ),
    "max_abs_beta_deg": (pa.float64(), "largest |beta| over the run [deg]"),
    "alpha_trim_deg": (
        pa.float64(),
        "angle of attack the predictions were made at [deg] (the JSBSim run's trimmed alpha under assumptions='full')",
    ),
    "diverged": (
        pa.bool_(),
        "the run stopped early because |beta| passed the limit or a state became non-finite (null for a failed run)",
    ),
    "error": (pa.string(), "empty for a successful run, else 'ExceptionType: message' of the last attempt"),
    "note": (
        pa.string(),
        "remarks on the run: k estimate too short, k_lateral unavailable, warnings raised during the run",
    ),
    "wall_time_s": (
        pa.float64(),
        "wall-clock time of the run in the worker [s] (all of run_one: simulation and predictions)",
    ),
    "sim_time_s": (pa.float64(), "wall-clock time inside the JSBSim run itself [s]"),
    "worker": (pa.string(), "the Dask worker that ran it (address); not reproducible"),
}


@functools.lru_cache(maxsize=1)
def code_fingerprint() -> str:
    """SHA-256 (first 16 hex digits) of this package's Python sources, read once per process
    (near when its modules were imported): two processes with the same fingerprint run the
    same code, whatever ``__version__`` says."""
    h = hashlib.sha256()
    pkg = Path(__file__).resolve().parents[1]
    for p in sorted(pkg.rglob("*.py")):
        h.update(str(p.relative_to(pkg)).encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def schema() -> pa.Schema:
    """The Arrow schema of every part file (column order is the public order)."""
    fields = [pa.field("run_id", pa.int64()), pa.field("seed", pa.int64())]
    for name, (kind, _) in INPUTS.items():
        fields.append(pa.field(name, pa.string() if kind == "str" else pa.float64()))
    fields += [pa.field(n, t) for n, (t, _) in OUTPUT_COLUMNS.items()]
    return pa.schema(fields)


def column_notes() -> dict[str, str]:
    """One line per store column saying what it holds (written into the manifest)."""
    notes = {"run_id": "run id, 0 .. runs-1", "seed": "the run's seed (SeedSequence.spawn)"}
    notes.update({n: f"sampled input {n}" for n in INPUTS})
    notes.update({n: d for n, (_, d) in OUTPUT_COLUMNS.items()})
    if importlib.util.find_spec("hsv_jsbsim.stability.lateral") is None:
        notes["k_lateral"] = (
            "NaN in every run: hsv_jsbsim.stability.lateral (the 4-state lateral Floquet "
            "model) is not available in the build that wrote this store"
        )
    return notes


def atomic_write_table(path: Path, table: pa.Table) -> None:
    """Write a Parquet file atomically and durably (serialised in memory, then
    :func:`hsv_jsbsim.io.files.atomic_write_bytes` with ``fsync=True``)."""
    sink = pa.BufferOutputStream()
    pq.write_table(table, sink)
    atomic_write_bytes(path, sink.getvalue().to_pybytes(), fsync=True)


def _is_temporary(p: Path) -> bool:
    """A hidden temporary of :func:`hsv_jsbsim.io.files.atomic_output` (``.<name>.<pid>.<hex>.part``)
    that a killed writer left behind, or one of this store's 0.1 format (``.<name>.<hex>.tmp``)."""
    return p.name.startswith(".") and p.name.endswith((".part", ".tmp"))


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # pragma: no cover - platforms without directory fds
        return
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class ResultStore:
    """A results folder for one study (see the module docstring for the layout).

    ``ResultStore.create(out_dir, study, resume)`` opens or starts the folder for ``study``:
    a new or empty folder is started; a folder holding the same study is reopened only with
    ``resume=True``; a folder holding a different study, or any other non-empty folder, is
    refused with an InputError.  ``ResultStore.open(out_dir)`` opens an existing store for
    reading.
    """

    def __init__(self, root: Path, manifest: dict):
        self.root = Path(root)
        self.manifest = manifest
        self.results_dir = self.root / RESULTS
        self.histories_dir = self.root / HISTORIES
        self._stored: set[int] | None = None
        self._lock_fd: int | None = None

    def _lock(self) -> None:
        """Hold an exclusive lock on ``DIR/.lock`` while writing, so that two ``hsv mc run``
        on one folder cannot both write a run (the kernel drops it when the process dies)."""
        fd = os.open(self.root / LOCK, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(
                f"another process is writing to {str(self.root)!r} (hsv mc run holds {LOCK}); wait for it or stop it"
            ) from None
        self._lock_fd = fd

    def close(self) -> None:
        """Release the writer's lock."""
        if self._lock_fd is not None:
            os.close(self._lock_fd)
            self._lock_fd = None

    # ---------------------------------------------------------------- opening
    @classmethod
    def check(cls, out_dir, study: Study, resume: bool = False) -> dict | None:
        """Raise the InputError :meth:`create` would raise, writing nothing; return the
        folder's manifest when it holds this study (None for a new or empty folder)."""
        root = Path(out_dir)
        if root.exists() and not root.is_dir():
            raise InputError(f"output folder {str(root)!r} is a file")
        manifest_path = root / MANIFEST
        if manifest_path.is_file():
            try:
                old = json.loads(manifest_path.read_text())
            except ValueError:
                raise InputError(f"output folder {str(root)!r}: {MANIFEST} is unreadable") from None
            if old.get("fingerprint") != study.fingerprint():
                raise InputError(
                    f"output folder {str(root)!r} holds a different study "
                    f"({old.get('study_name', '?')!r}, fingerprint {old.get('fingerprint', '?')[:12]}"
                    f"; this one is {study.name!r}, {study.fingerprint()[:12]}): use another --out"
                )
            if not resume:
                raise InputError(
                    f"output folder {str(root)!r} already holds this study: pass "
                    f"--resume to finish it, or use another --out"
                )
            return old
        if root.is_dir() and any(not _own_leftover(p) for p in root.iterdir()):
            raise InputError(f"output folder {str(root)!r} is not empty and holds no study: use a new or empty folder")
        return None

    @classmethod
    def create(cls, out_dir, study: Study, resume: bool = False, code: str | None = None) -> ResultStore:
        """Open or start the store (see the class docstring); ``code`` is the source
        fingerprint of the workers that will write to it (default this process's)."""
        code = code_fingerprint() if code is None else code
        root = Path(out_dir)
        manifest_path = root / MANIFEST
        old = cls.check(root, study, resume)
        if old is not None:
            store = cls(root, old)
            store._lock()
            store._clean_temporaries()
            code = f"{__version__}+{code}"
            if code != f"{old.get('hsv_jsbsim_version')}+{old.get('code_fingerprint')}":
                # the runs stored so far came from other code: say so, and record it
                warnings.warn(
                    f"resuming {str(root)!r} with other hsv_jsbsim code ({code}) than "
                    f"the one that started it ({old.get('hsv_jsbsim_version')}+"
                    f"{old.get('code_fingerprint')}): the runs will not all match an "
                    f"uninterrupted study",
                    stacklevel=3,
                )
                resumed = store.manifest.setdefault("resumed_with_code", [])
                if code not in resumed:
                    resumed.append(code)
                    atomic_write_bytes(manifest_path, json.dumps(store.manifest, indent=2).encode(), fsync=True)
            return store
        root.mkdir(parents=True, exist_ok=True)
        store = cls(root, {})
        store._lock()
        (root / RESULTS).mkdir(exist_ok=True)
        if study.save_histories:
            (root / HISTORIES).mkdir(exist_ok=True)
        manifest = {
            "format": "hsv_jsbsim-mc-1",
            "study_name": study.name,
            "fingerprint": study.fingerprint(),
            "n_runs": study.n_runs,
            "sampled": study.sampled,
            "plan": study.plan,
            "study": study.config,
            "study_source": study.source_path,
            "hsv_jsbsim_version": __version__,
            "code_fingerprint": code,
            "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "columns": column_notes(),
        }
        atomic_write_bytes(root / STUDY_COPY, study.source_text.encode(), fsync=True)
        # the manifest last: its presence marks a complete, initialised store
        atomic_write_bytes(manifest_path, json.dumps(manifest, indent=2).encode(), fsync=True)
        _fsync_dir(root)
        store.manifest = manifest
        return store

    @classmethod
    def open(cls, out_dir) -> ResultStore:
        root = Path(out_dir)
        path = root / MANIFEST
        if not path.is_file():
            raise InputError(f"{str(root)!r} is not a Monte Carlo results folder (no {MANIFEST})")
        return cls(root, json.loads(path.read_text()))

    def _clean_temporaries(self) -> None:
        for folder in (self.results_dir, self.histories_dir, self.root):
            if folder.is_dir():
                for p in folder.iterdir():
                    if _is_temporary(p) and p.is_file():
                        p.unlink(missing_ok=True)

    # ---------------------------------------------------------------- reading
    def part_files(self) -> list[Path]:
        if not self.results_dir.is_dir():
            return []
        return sorted(p for p in self.results_dir.glob("part-*.parquet"))

    def stored_ids(self) -> set[int]:
        """The run ids already in the store (reads only the run_id column)."""
        if self._stored is None:
            ids: set[int] = set()
            for p in self.part_files():
                ids.update(pq.read_table(p, columns=["run_id"]).column(0).to_pylist())
            self._stored = ids
        return set(self._stored)

    def n_failed(self) -> int:
        """How many stored runs failed (non-empty error)."""
        n = 0
        for p in self.part_files():
            err = pq.read_table(p, columns=["error"]).column(0).to_pylist()
            n += sum(1 for e in err if e)
        return n

    def read(self) -> pd.DataFrame:
        """All stored rows, sorted by run_id, with the study and version in ``attrs``."""
        parts = self.part_files()
        if parts:
            table = pa.concat_tables([pq.read_table(p, schema=schema()) for p in parts])
        else:
            table = schema().empty_table()
        df = table.to_pandas(types_mapper={pa.bool_(): pd.BooleanDtype()}.get)
        df = df.sort_values("run_id", kind="stable").reset_index(drop=True)
        df.attrs.update(
            study=self.manifest.get("study"),
            study_name=self.manifest.get("study_name"),
            fingerprint=self.manifest.get("fingerprint"),
            hsv_jsbsim_version=self.manifest.get("hsv_jsbsim_version"),
            n_runs=self.manifest.get("n_runs"),
            sampled=self.manifest.get("sampled"),
            plan=self.manifest.get("plan"),
        )
        return df

    # ---------------------------------------------------------------- writing
    def history_path(self, run_id: int) -> Path:
        return self.histories_dir / f"run-{int(run_id):07d}.parquet"

    def write_history(self, run_id: int, history: pd.DataFrame) -> None:
        """Store one run's time history (before its row, see the module docstring)."""
        self.histories_dir.mkdir(exist_ok=True)
        table = pa.Table.from_pandas(history.reset_index(drop=True), preserve_index=False)
        meta = dict(table.schema.metadata or {})
        meta[b"hsv_jsbsim_run"] = json.dumps(
            {
                "run_id": int(run_id),
                "study": self.manifest.get("study_name"),
                "hsv_jsbsim_version": __version__,
                "attrs": to_jsonable(getattr(history, "attrs", {})),
            }
        ).encode()
        atomic_write_table(self.history_path(run_id), table.replace_schema_metadata(meta))

    def write_rows(self, rows: list[dict]) -> Path | None:
        """Write finished runs' rows as one new part file; return its path (None if empty)."""
        if not rows:
            return None
        stored = self.stored_ids()
        ids = [int(r["run_id"]) for r in rows]
        dup = sorted(set(ids) & stored) or sorted({i for i in ids if ids.count(i) > 1})
        if dup:
            raise RuntimeError(f"run {dup[0]} is already stored in {self.root}")
        sch = schema()
        cols = {f.name: [r.get(f.name) for r in rows] for f in sch}
        table = pa.Table.from_pydict(cols, schema=sch)
        meta = {
            b"hsv_jsbsim_version": __version__.encode(),
            b"code_fingerprint": str(self.manifest.get("code_fingerprint")).encode(),
            b"study_fingerprint": str(self.manifest.get("fingerprint")).encode(),
        }
        table = table.replace_schema_metadata(meta)
        self.results_dir.mkdir(exist_ok=True)
        path = self.results_dir / f"part-{min(ids):07d}-{uuid.uuid4().hex[:12]}.parquet"
        atomic_write_table(path, table)
        self._stored = stored | set(ids)
        return path


def _own_leftover(p: Path) -> bool:
    """A file a store writes before its manifest (a start killed before it finished)."""
    if p.name in (LOCK, STUDY_COPY) or _is_temporary(p):
        return True
    return p.is_dir() and p.name in (RESULTS, HISTORIES) and not any(p.iterdir())


def load_results(out_dir) -> pd.DataFrame:
    """The results of a study folder as a DataFrame, one row per stored run, sorted by run_id.

    Columns: ``run_id, seed``, every input (``altitude_m, mach, alpha_deg, cg_offset_m,
    prms_scale, fluctuation, freq_hz, beta0_deg``), ``k_jsbsim, k_mathieu, k_lateral``
    [log10/s], ``max_abs_beta_deg, diverged`` (nullable boolean, NA for failed runs),
    ``error`` (empty when the run succeeded), ``wall_time_s, sim_time_s, worker``.
    ``attrs`` holds the study (``study``, its ``fingerprint``, ``sampled`` inputs, ``plan``,
    ``n_runs``) and the ``hsv_jsbsim_version`` that wrote it.
    """
    return ResultStore.open(out_dir).read()
