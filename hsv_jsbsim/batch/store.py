"""The Monte Carlo results store: a Parquet dataset of atomic, checksummed part files.

Layout of a results folder ``DIR``::

    DIR/manifest.json         study fingerprint, canonical study, package version, columns
    DIR/study.toml            the study file as given
    DIR/results/part-<first run id>-<SHA-256>.parquet   one row per finished run (a part
                              holds one or more rows; 16 hex digits of the file's SHA-256)
    DIR/histories/run-<id>.parquet   time histories, only when the study saves them
    DIR/.lock                 while ``hsv mc run`` writes: its pid, host and start time

Every file is written by :func:`hsv_jsbsim.io.files.atomic_write_bytes` with ``fsync=True``: a
hidden temporary name in the same folder, flushed to disk and then renamed (``os.replace``,
atomic on POSIX), so a reader never sees half a file and a process killed at any moment
(``kill -9``) leaves only complete parts plus perhaps a hidden temporary that the next
:class:`ResultStore` open deletes.  A run's history is renamed into place before
the part holding its row, so a stored row always has its history.  Each run is written once:
:func:`hsv_jsbsim.batch.runner.run_study` submits only the ids not yet stored (``--resume``), and
:meth:`ResultStore.write_rows` refuses an id that is already stored.

**Healing** (:meth:`ResultStore.audit`): before a resume, every part file is checked: its SHA-256
against its name (parts of 0.2 stores written before the checksums, named with 12 random hex
digits, are not), that it is a readable Parquet file with this version's columns, that it comes
from this study (the study fingerprint in its metadata) and that its run ids belong to the study
and to no other part.  A part that fails (truncated, corrupt, from a different study, copied in
twice) is renamed ``<name>.set-aside`` (never deleted), reported in one line, and its runs are
run again; reading a store (:func:`load_results`) refuses one with such a part instead of
returning its rows.

**The lock** ``DIR/.lock``: an exclusive ``flock`` held while a process writes (the kernel
releases it when the process dies), with the holder's pid, host and start time in the file.  It
is removed when the writer closes the store (a study that finished, failed or was interrupted
cleanly); one left by a killed process is recognised (no process holds it; its pid is named)
and taken over with a message.

A store written by another version with other columns (0.1's, for one) is not resumed: the
message says so and what to do (it stays readable).
"""

from __future__ import annotations

import fcntl
import hashlib
import importlib.util
import json
import os
import re
import socket
import time
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from hsv_jsbsim import __version__
from hsv_jsbsim.batch.fingerprint import code_fingerprint
from hsv_jsbsim.batch.study import INPUTS, Study
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import atomic_write_bytes
from hsv_jsbsim.io.jsonsafe import to_jsonable

MANIFEST = "manifest.json"
STUDY_COPY = "study.toml"
RESULTS = "results"
HISTORIES = "histories"
LOCK = ".lock"
#: The manifest's ``format`` of this version (parts named by their checksum); ``-1`` stores (0.1
#: and early 0.2) are read and, with this version's columns, resumed too.
FORMAT = "hsv_jsbsim-mc-2"
#: Suffix given to a part file set aside by :meth:`ResultStore.heal`.
SET_ASIDE = ".set-aside"
#: A part file's name: the first run id it holds, then 16 hex digits of its SHA-256 (or, in
#: stores written before the checksums, 12 random hex digits).
PART_NAME = re.compile(r"part-(\d{7})-([0-9a-f]{16}|[0-9a-f]{12})\.parquet")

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
        "wall-clock time of the run in the worker [s] (the JSBSim run and its growth fit; a study's "
        "client adds the predictions)",
    ),
    "sim_time_s": (pa.float64(), "wall-clock time inside the JSBSim run itself [s]"),
    "worker": (pa.string(), "the Dask worker that ran it (address); not reproducible"),
}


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
        self._tables: dict[Path, pa.Table] | None = None  # the sound parts (audit), read once
        self._lock_fd: int | None = None
        #: one-line messages for the user from opening the store (a lock taken over, parts set
        #: aside, other code); :func:`hsv_jsbsim.batch.runner.run_study` prints them
        self.notes: list[str] = []

    def _lock(self) -> None:
        """Hold an exclusive lock on ``DIR/.lock`` while writing, so that two ``hsv mc run``
        on one folder cannot both write a run (the kernel drops it when the process dies), and
        write this process's pid, host and start time into it.  A lock file that no process
        holds (left by a killed run) is taken over, with a note naming its pid."""
        path = self.root / LOCK
        while True:
            try:
                fd, created = os.open(path, os.O_RDWR | os.O_CREAT | os.O_EXCL, 0o644), True
            except FileExistsError:
                try:
                    fd, created = os.open(path, os.O_RDWR), False
                except FileNotFoundError:  # removed by its holder meanwhile
                    continue
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _describe_holder(_read_holder(fd))
                os.close(fd)
                raise InputError(
                    f"another process is writing to {str(self.root)!r} ({holder}hsv mc run holds {LOCK}); "
                    f"wait for it or stop it"
                ) from None
            try:  # the holder before us may have removed the file between our open and flock
                same = os.fstat(fd).st_ino == os.stat(path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        if not created:  # a lock file that no process holds: left by a killed writer
            self.notes.append(_takeover_note(_read_holder(fd)))
        info = {"pid": os.getpid(), "host": socket.gethostname(), "started_utc": _utc_now()}
        os.ftruncate(fd, 0)
        os.pwrite(fd, (json.dumps(info) + "\n").encode(), 0)
        os.fsync(fd)
        self._lock_fd = fd

    def close(self) -> None:
        """Release the writer's lock and remove ``DIR/.lock`` (still holding it, so that a
        process waiting to open it sees a removed file and makes its own)."""
        fd, self._lock_fd = self._lock_fd, None
        if fd is None:
            return
        path = self.root / LOCK
        try:
            if os.fstat(fd).st_ino == os.stat(path).st_ino:
                path.unlink()
        except FileNotFoundError:
            pass
        finally:
            os.close(fd)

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
            _check_columns(root, old)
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
            try:
                store._clean_temporaries()
                store.heal()
                code = f"{__version__}+{code}"
                if code != f"{old.get('hsv_jsbsim_version')}+{old.get('code_fingerprint')}":
                    # the runs stored so far came from other code: say so, and record it
                    store.notes.append(
                        f"resuming {str(root)!r} with other hsv_jsbsim code ({code}) than the one that "
                        f"started it ({old.get('hsv_jsbsim_version')}+{old.get('code_fingerprint')}): "
                        f"the runs will not all match an uninterrupted study"
                    )
                    resumed = store.manifest.setdefault("resumed_with_code", [])
                    if code not in resumed:
                        resumed.append(code)
                        atomic_write_bytes(manifest_path, json.dumps(store.manifest, indent=2).encode(), fsync=True)
            except BaseException:
                store.close()
                raise
            return store
        root.mkdir(parents=True, exist_ok=True)
        store = cls(root, {})
        store._lock()
        try:
            store._start(study, code)
        except BaseException:
            store.close()
            raise
        return store

    def _start(self, study: Study, code: str) -> None:
        """Write a new store's folders, study copy and manifest (the manifest last)."""
        root = self.root
        (root / RESULTS).mkdir(exist_ok=True)
        if study.save_histories:
            (root / HISTORIES).mkdir(exist_ok=True)
        manifest = {
            "format": FORMAT,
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
        atomic_write_bytes(root / MANIFEST, json.dumps(manifest, indent=2).encode(), fsync=True)
        _fsync_dir(root)
        self.manifest = manifest

    @classmethod
    def open(cls, out_dir) -> ResultStore:
        root = Path(out_dir)
        path = root / MANIFEST
        if not path.is_file():
            raise InputError(f"{str(root)!r} is not a Monte Carlo results folder (no {MANIFEST})")
        try:
            manifest = json.loads(path.read_text())
        except ValueError:
            raise InputError(f"results folder {str(root)!r}: {MANIFEST} is unreadable") from None
        return cls(root, manifest)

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

    def audit(self, columns: bool = True) -> tuple[dict[Path, pa.Table], list[tuple[Path, str]]]:
        """Check every part file (module docstring, "Healing"); returns ``(good, bad)``: the good
        parts' tables by path, and ``(path, reason)`` of each bad one, reading every byte once.
        ``columns=False`` accepts parts with fewer columns than this version's (to read a 0.1
        store); a part whose run ids are already in an earlier part (by name) is bad."""
        good: dict[Path, pa.Table] = {}
        bad: list[tuple[Path, str]] = []
        owner: dict[int, Path] = {}
        for p in self.part_files():
            table, reason = self._check_part(p, columns)
            if table is not None:
                ids = table.column("run_id").to_pylist()
                dup = sorted(i for i in ids if i in owner)
                if dup:
                    table, reason = None, f"holds run {dup[0]}, already stored in {owner[dup[0]].name}"
                else:
                    owner.update(dict.fromkeys(ids, p))
            if table is None:
                bad.append((p, reason))
            else:
                good[p] = table
        return good, bad

    def _check_part(self, path: Path, columns: bool) -> tuple[pa.Table | None, str]:
        """``(table, "")`` for a sound part, ``(None, reason)`` otherwise."""
        m = PART_NAME.fullmatch(path.name)
        if m is None:
            return None, "not named like the parts hsv mc run writes"
        try:
            data = path.read_bytes()
        except OSError as exc:
            return None, f"unreadable ({exc.strerror or exc})"
        digest = m.group(2)
        if len(digest) == 16 and hashlib.sha256(data).hexdigest()[:16] != digest:
            return None, "truncated or corrupt (its SHA-256 does not match its name)"
        try:
            table = pq.read_table(pa.BufferReader(data))
        except Exception:  # noqa: BLE001 - any reader error: the file is not a sound Parquet file
            return None, "truncated or corrupt (not a readable Parquet file)"
        want = schema()
        have = table.schema.remove_metadata()
        if columns and not have.equals(want):
            return None, f"written with other columns ({_column_difference(have.names, want.names)})"
        if not columns and any(f.name not in want.names or want.field(f.name).type != f.type for f in have):
            return None, f"written with other columns ({_column_difference(have.names, want.names)})"
        fp = (table.schema.metadata or {}).get(b"study_fingerprint", b"").decode()
        if fp != self.manifest.get("fingerprint"):
            return None, f"from a different study (fingerprint {fp[:12] or 'none'})"
        if "run_id" not in have.names:
            return None, "has no run ids"
        ids = table.column("run_id").to_pylist()
        n = int(self.manifest.get("n_runs") or 0)
        if not ids or any(i is None or not 0 <= i < n for i in ids) or len(set(ids)) != len(ids):
            return None, f"holds run ids that are not this study's 0..{n - 1}, or one twice"
        if int(m.group(1)) != min(ids):
            return None, f"its name says run {int(m.group(1))} first, it holds {min(ids)}"
        return table, ""

    def heal(self) -> list[Path]:
        """Set aside every bad part (:meth:`audit`): rename it ``<name>.set-aside`` (never
        delete), with one note each; their runs count as not stored.  Needs the lock (called by
        :meth:`create` on a resume).  Returns the new paths."""
        if self._lock_fd is None:
            raise RuntimeError("ResultStore.heal needs the writer's lock (ResultStore.create)")
        good, bad = self.audit()
        moved = []
        for path, reason in bad:
            target = path.with_name(path.name + SET_ASIDE)
            k = 1
            while target.exists():
                k += 1
                target = path.with_name(f"{path.name}{SET_ASIDE}-{k}")
            os.replace(path, target)
            moved.append(target)
            self.notes.append(
                f"set aside {path.relative_to(self.root)} ({reason}) as {target.name}; its runs will be run again"
            )
        if moved:
            _fsync_dir(self.results_dir)
        self._tables = good
        self._stored = {i for t in good.values() for i in t.column("run_id").to_pylist()}
        return moved

    def _good_tables(self) -> dict[Path, pa.Table]:
        if self._tables is None:
            self._tables, _ = self.audit()
        return self._tables

    def stored_ids(self) -> set[int]:
        """The run ids in the store's sound parts (:meth:`audit`; a bad part's runs are not
        stored: a resume sets it aside and runs them again)."""
        if self._stored is None:
            self._stored = {i for t in self._good_tables().values() for i in t.column("run_id").to_pylist()}
        return set(self._stored)

    def n_failed(self) -> int:
        """How many stored runs failed (non-empty error)."""
        return sum(sum(1 for e in t.column("error").to_pylist() if e) for t in self._good_tables().values())

    def read(self) -> pd.DataFrame:
        """All stored rows, sorted by run_id, with the study and version in ``attrs``.  A store
        with a bad part (:meth:`audit`) is refused, naming it: its rows would be wrong or
        missing (``hsv mc run --resume`` sets it aside and runs its runs again)."""
        good, bad = self.audit(columns=False)
        if bad:
            path, reason = bad[0]
            more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
            raise InputError(
                f"results folder {str(self.root)!r}: part {path.name} is {reason}{more}: resume the study "
                f"(hsv mc run STUDY --out {self.root} --resume) to set it aside and run its runs again"
            )
        sch = schema()
        if good:
            table = pa.concat_tables([_conform(t, sch) for t in good.values()])
        else:
            table = sch.empty_table()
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
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        data = sink.getvalue().to_pybytes()
        path = self.results_dir / f"part-{min(ids):07d}-{hashlib.sha256(data).hexdigest()[:16]}.parquet"
        atomic_write_bytes(path, data, fsync=True)
        _fsync_dir(self.results_dir)
        self._stored = stored | set(ids)
        if self._tables is not None:
            self._tables[path] = table
        return path


def _conform(table: pa.Table, sch: pa.Schema) -> pa.Table:
    """``table`` with the columns of ``sch`` in its order (nulls for a column it lacks: a part
    of a 0.1 store)."""
    cols = [table.column(f.name) if f.name in table.schema.names else pa.nulls(table.num_rows, f.type) for f in sch]
    return pa.Table.from_arrays(cols, schema=sch)


def _column_difference(have: list[str], want: list[str]) -> str:
    missing = [n for n in want if n not in have]
    extra = [n for n in have if n not in want]
    parts = []
    if missing:
        parts.append(
            f"without {', '.join(missing[:3])}" + (f" and {len(missing) - 3} more" if len(missing) > 3 else "")
        )
    if extra:
        parts.append(f"with {', '.join(extra[:3])}" + (f" and {len(extra) - 3} more" if len(extra) > 3 else ""))
    return "; ".join(parts) or "in another order or with other types"


def _check_columns(root: Path, manifest: dict) -> None:
    """InputError unless the store's columns (its manifest) are this version's: a store of
    another schema (0.1's) cannot be resumed, its new rows would not match its old ones."""
    have = list(manifest.get("columns") or {})
    want = schema().names
    if set(have) != set(want):
        version = manifest.get("hsv_jsbsim_version", "?")
        raise InputError(
            f"output folder {str(root)!r} was written by hsv_jsbsim {version}, whose results have other "
            f"columns ({_column_difference(have, want)}): hsv_jsbsim {__version__} cannot resume it; run the "
            f"study again into a new --out (the old folder stays readable: hsv mc summarize {root})"
        )


def _utc_now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())


def _read_holder(fd: int) -> dict:
    """What a lock file says about its holder (pid, host, started_utc); {} for an empty or
    unreadable one (a 0.1 store's, or a writer killed before it wrote its pid)."""
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode())
    except (OSError, ValueError):
        return {}
    return info if isinstance(info, dict) else {}


def _describe_holder(info: dict) -> str:
    if "pid" not in info:
        return ""
    return f"pid {info['pid']} on {info.get('host', '?')}, started {info.get('started_utc', '?')}: "


def _pid_alive(pid) -> bool | None:
    """Whether process ``pid`` of this host exists (None: cannot tell)."""
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    except (OSError, ValueError, TypeError, OverflowError):
        return None
    return True


def _takeover_note(info: dict) -> str:
    """The message for a lock file that no process holds."""
    if "pid" not in info:
        return f"took over the {LOCK} left by an earlier hsv mc run (no process holds it)"
    pid, host = info["pid"], info.get("host", "?")
    alive = _pid_alive(pid) if host == socket.gethostname() else None
    state = {False: "which is no longer running", True: "which no longer holds it", None: "which no longer holds it"}[
        alive
    ]
    return f"took over the stale {LOCK} of process {pid} on {host} (started {info.get('started_utc', '?')}), {state}"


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
