"""Monte Carlo study files: parsing, validation and the sampling plan.

A study is a TOML file (examples and the full key reference in ``data/studies/``) that names a
vehicle, a nominal flight condition, the dispersions of the sampled inputs, a sampling plan, a
number of runs, a master seed and the outputs wanted.  :func:`load_study` checks every key and
value before any run starts (one :class:`~hsv_jsbsim.errors.InputError` naming the bad key) and
returns a :class:`Study`, whose :meth:`Study.specs` are the picklable run specifications given to
:func:`hsv_jsbsim.batch.runner.run_one`.

Sampled inputs (SI except names ending in ``_deg``):

=================  =======  ===========================================================
key                unit     meaning
=================  =======  ===========================================================
``altitude_m``     m        initial geometric altitude
``mach``           1        initial flight Mach number
``alpha_deg``      deg      angle of attack
``cg_offset_m``    m        shift of the centre of gravity along body x (forward > 0)
``prms_scale``     1        factor on the fluctuating derivatives (Mathieu b -> scale x b)
``fluctuation``    --       fluctuation model: "none", "sine", "sine-additive", "broadband"
``freq_hz``        Hz       fluctuation frequency
``beta0_deg``      deg      initial sideslip
=================  =======  ===========================================================

Each dispersion is one of

* a fixed value: ``mach = 10.0``;
* a list: ``mach = [8.0, 10.0, 12.0]``;
* a range: ``altitude_m = {start = 20000.0, stop = 50000.0, num = 4}`` (end points included,
  like ``numpy.linspace``) or ``{start = .., stop = .., step = ..}`` (stop included when it
  falls on the step);
* a distribution: ``{dist = "uniform", low = .., high = ..}``, ``{dist = "normal", mean = ..,
  std = ..}``, ``{dist = "truncnorm", mean = .., std = .., low = .., high = ..}``.

The optional ``[fluctuation]`` section holds settings of the injected fluctuation common to every
run: ``amplitude = "peak"`` (the default: the sine's peak is the p_rms model's, as in the paper)
or ``"rms"`` (peak = sqrt(2) x that: the sine's rms equals the broadband model's), the convention
of :class:`hsv_jsbsim.prms.signals.FluctuationSpec`; each run's specification carries it as
``fluctuation_amplitude``.  A study that leaves it at its default has the fingerprint it had before
the section existed.

Sampling plans: ``"grid"`` (the full factorial of the fixed values, lists and ranges; no
distributions), ``"lhs"`` (Latin hypercube over every non-fixed input: a range counts as a
uniform distribution over it, a list as equally likely values) and ``"random"`` (independent
draws).  Sampled CG offsets are rounded to :data:`CG_RESOLUTION_M` (1 mm), the value flown and
stored, because each distinct offset needs its own JSBSim aircraft (written once, cached).  Every run has an integer
id ``0 .. runs-1`` and a seed derived from the master seed by ``numpy.random.SeedSequence(seed).spawn(runs)`` (the
run's 63-bit seed is the first two 32-bit words of its child's state), so a single run can be rebuilt with
``Study.spec(run_id)`` and re-run alone with the same numbers.  Under ``"random"`` the inputs of run *i* are drawn
from a generator seeded by a grandchild of that run's child, so they do not depend on how many runs the
study has; the Latin hypercube is one joint design drawn from
``SeedSequence(seed, spawn_key=(2**31,))``.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import stats
from scipy.stats import qmc

from hsv_jsbsim.aero.atmosphere import MAX_ALTITUDE_M
from hsv_jsbsim.batch.envelope import check_envelope as _check_envelope
from hsv_jsbsim.batch.envelope import check_interval
from hsv_jsbsim.errors import InputError
from hsv_jsbsim.io.files import read_toml
from hsv_jsbsim.jsbsim.limits import check_run_length
from hsv_jsbsim.prms.signals import AMPLITUDES
from hsv_jsbsim.vehicle.geometry import available_vehicles

#: Sampled inputs, in the order of the store's columns and of the grid's axes (the last varies
#: fastest), with their type ("float" or "str") and the nominal value used when neither
#: ``[nominal]`` nor ``[dispersions]`` gives one.
INPUTS: dict[str, tuple[str, object]] = {
    "altitude_m": ("float", 20000.0),
    "mach": ("float", 10.0),
    "alpha_deg": ("float", 0.0),
    "cg_offset_m": ("float", 0.0),
    "prms_scale": ("float", 1.0),
    "fluctuation": ("str", "sine"),
    "freq_hz": ("float", 1.0),
    "beta0_deg": ("float", 1.0),
}

#: Fluctuation models a study may ask for (``simulation.simulate``'s ``fluctuation["model"]``;
#: ``"none"`` runs without injection).
FLUCTUATION_MODELS = ("none", "sine", "sine-additive", "broadband")

PLANS = ("grid", "lhs", "random")
DISTRIBUTIONS = {"uniform": ("low", "high"), "normal": ("mean", "std"), "truncnorm": ("mean", "std", "low", "high")}
ASSUMPTIONS = ("full", "paper")

#: section -> key -> type of the study file (None: a section with its own checks)
_SCHEMA: dict[str, dict[str, type] | None] = {
    "study": {"name": str, "description": str, "vehicle": str, "plan": str, "runs": int, "seed": int, "retries": int},
    "simulation": {"duration_s": float, "dt_s": float, "assumptions": str},
    "nominal": {k: (float if t == "float" else str) for k, (t, _) in INPUTS.items()},
    "dispersions": None,  # checked by _parse_dispersion
    "outputs": {"save_histories": bool, "part_rows": int, "flush_interval_s": float},
    "fluctuation": {"amplitude": str},
}
_DEFAULTS: dict[str, dict[str, object]] = {
    "study": {"description": "", "vehicle": "htv2_like", "plan": "grid", "retries": 2},
    "simulation": {"duration_s": 20.0, "dt_s": 0.001, "assumptions": "full"},
    "fluctuation": {"amplitude": "peak"},
    "outputs": {"save_histories": False, "part_rows": 64, "flush_interval_s": 5.0},
}
_REQUIRED = {"study": ("name", "seed")}

#: (section, key) pairs that do not change a study's runs (see Study.canonical)
_NOT_IDENTITY = (
    ("study", "retries"),
    ("study", "description"),
    ("outputs", "part_rows"),
    ("outputs", "flush_interval_s"),
)

#: sampled CG offsets are rounded to this lattice [m] (each distinct value is its own aircraft)
CG_RESOLUTION_M = 0.001

#: Most runs a study has (and values a range expands to): the plan, the seeds and the run
#: specifications are held in memory.
MAX_RUNS = 1_000_000
#: spawn key of the Latin-hypercube generator (run children use keys (0,) .. (runs-1,))
LHS_SPAWN_KEY = (2**31,)


# ----------------------------------------------------------------------------- dispersions
@dataclass(frozen=True)
class Dispersion:
    """One sampled input: ``kind`` is "fixed", "list", "range" or "dist".

    ``values`` holds the discrete values of a fixed value, list or range (a range expanded as
    for the grid); ``dist`` the distribution name and ``params`` its parameters.
    """

    name: str
    kind: str
    values: tuple = ()
    dist: str = ""
    params: dict = field(default_factory=dict)

    def support(self) -> tuple[float, float]:
        """The closed interval every sample lies in (infinite for a normal distribution)."""
        if self.kind in ("fixed", "list"):
            return (min(self.values), max(self.values))
        if self.kind == "range":
            return (min(self.values), max(self.values))
        if self.dist == "uniform" or self.dist == "truncnorm":
            return (self.params["low"], self.params["high"])
        return (-math.inf, math.inf)

    def from_unit(self, u: np.ndarray) -> np.ndarray:
        """Map uniform deviates ``u`` in [0, 1) to samples (inverse CDF), vectorised."""
        u = np.asarray(u, dtype=float)
        if self.kind in ("fixed", "list"):
            idx = np.minimum((u * len(self.values)).astype(int), len(self.values) - 1)
            return np.asarray(self.values, dtype=object if isinstance(self.values[0], str) else float)[idx]
        if self.kind == "range":
            lo, hi = self.values[0], self.values[-1]
            return lo + u * (hi - lo)
        p = self.params
        if self.dist == "uniform":
            return p["low"] + u * (p["high"] - p["low"])
        if self.dist == "normal":
            return stats.norm.ppf(u, loc=p["mean"], scale=p["std"])
        a = (p["low"] - p["mean"]) / p["std"]
        b = (p["high"] - p["mean"]) / p["std"]
        return stats.truncnorm.ppf(u, a, b, loc=p["mean"], scale=p["std"])


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _number(where: str, v) -> float:
    if not _is_number(v):
        raise InputError(f"{where} must be a number, got {v!r} ({type(v).__name__})")
    if not math.isfinite(v):
        raise InputError(f"{where} must be finite, got {v!r}")
    return float(v)


def _parse_dispersion(name: str, raw) -> Dispersion:
    where = f"[dispersions] {name}"
    kind_type = INPUTS[name][0]
    if kind_type == "str":
        if isinstance(raw, str):
            return Dispersion(name, "fixed", (raw,))
        if isinstance(raw, list):
            if not raw:
                raise InputError(f"{where} is an empty list")
            for v in raw:
                if not isinstance(v, str):
                    raise InputError(f"{where} must be a string or a list of strings, got {v!r}")
            return Dispersion(name, "list", tuple(raw))
        raise InputError(f"{where} must be a string or a list of strings, got {raw!r}")
    if _is_number(raw):
        return Dispersion(name, "fixed", (_number(where, raw),))
    if isinstance(raw, list):
        if not raw:
            raise InputError(f"{where} is an empty list")
        return Dispersion(name, "list", tuple(_number(f"{where}[{i}]", v) for i, v in enumerate(raw)))
    if not isinstance(raw, dict):
        raise InputError(
            f"{where} must be a number, a list, a range table or a distribution "
            f"table, got {raw!r} ({type(raw).__name__})"
        )
    if "dist" in raw:
        dist = raw["dist"]
        if dist not in DISTRIBUTIONS:
            raise InputError(f"{where}: unknown distribution {dist!r}; choose from {', '.join(DISTRIBUTIONS)}")
        need = DISTRIBUTIONS[dist]
        unknown = sorted(set(raw) - set(need) - {"dist"})
        if unknown:
            raise InputError(f"{where}: unknown key {unknown[0]!r} for a {dist} distribution (keys: {', '.join(need)})")
        missing = [k for k in need if k not in raw]
        if missing:
            raise InputError(f"{where}: a {dist} distribution needs {missing[0]!r}")
        p = {k: _number(f"{where}.{k}", raw[k]) for k in need}
        if "std" in p and p["std"] <= 0:
            raise InputError(f"{where}.std must be > 0, got {p['std']!r}")
        if "low" in p and not p["low"] < p["high"]:
            raise InputError(f"{where}: empty interval, low={p['low']!r} must be < high={p['high']!r}")
        if dist == "truncnorm" and not p["low"] <= p["mean"] <= p["high"]:
            # allowed by scipy, but almost always a typo; the sample would sit at one end
            raise InputError(f"{where}: mean={p['mean']!r} lies outside [low, high] = [{p['low']!r}, {p['high']!r}]")
        return Dispersion(name, "dist", dist=dist, params=p)
    keys = set(raw)
    unknown = sorted(keys - {"start", "stop", "num", "step"})
    if unknown:
        raise InputError(
            f"{where}: unknown key {unknown[0]!r} (a range takes start, stop and "
            f"num or step; a distribution takes dist = ...)"
        )
    for k in ("start", "stop"):
        if k not in raw:
            raise InputError(f"{where}: a range needs {k!r}")
    start, stop = _number(f"{where}.start", raw["start"]), _number(f"{where}.stop", raw["stop"])
    if ("num" in raw) == ("step" in raw):
        raise InputError(f"{where}: a range needs exactly one of 'num' or 'step'")
    if "num" in raw:
        num = raw["num"]
        if not isinstance(num, int) or isinstance(num, bool):
            raise InputError(f"{where}.num must be an integer, got {num!r}")
        if num < 1:
            raise InputError(f"{where}: empty range (num={num})")
        if num > MAX_RUNS:
            raise InputError(f"{where}: num = {num} is more than {MAX_RUNS} values")
        if num > 1 and start == stop:
            raise InputError(f"{where}: empty range (start == stop = {start!r} with num={num})")
        values = np.linspace(start, stop, num)
    else:
        step = _number(f"{where}.step", raw["step"])
        if step == 0 or (stop - start) / step < 0:
            raise InputError(f"{where}: empty range (start={start!r}, stop={stop!r}, step={step!r})")
        if not (stop - start) / step < MAX_RUNS:  # (also inf: a span that overflows)
            raise InputError(f"{where}: the range has more than {MAX_RUNS} values")
        n = int(math.floor((stop - start) / step * (1 + 1e-12))) + 1
        values = start + step * np.arange(n)
    return Dispersion(name, "range", tuple(float(v) for v in values))


# ----------------------------------------------------------------------------- the study
@dataclass(frozen=True)
class Study:
    """A parsed, validated study (see the module docstring for the file format)."""

    config: dict  # every section with defaults filled in (JSON-serialisable)
    dispersions: dict  # name -> Dispersion, one per entry of INPUTS
    source_text: str = ""  # the TOML text the study was read from
    source_path: str = ""

    @property
    def name(self) -> str:
        return self.config["study"]["name"]

    @property
    def plan(self) -> str:
        return self.config["study"]["plan"]

    @property
    def n_runs(self) -> int:
        return self.config["study"]["runs"]

    @property
    def seed(self) -> int:
        return self.config["study"]["seed"]

    @property
    def retries(self) -> int:
        return self.config["study"]["retries"]

    @property
    def save_histories(self) -> bool:
        return self.config["outputs"]["save_histories"]

    @property
    def sampled(self) -> list[str]:
        """Names of the inputs that vary between runs (not fixed), in INPUTS order."""
        return [n for n, d in self.dispersions.items() if d.kind != "fixed"]

    def canonical(self) -> str:
        """The study as canonical JSON (sorted keys): equal for equal studies, whatever the
        TOML's layout, comments or key order.  Settings that change how a study is run but
        not its runs' numbers (``retries``, ``description``, ``part_rows``,
        ``flush_interval_s``) are left out, so a study may be resumed with other values."""
        cfg = copy.deepcopy(self.config)
        for section, key in _NOT_IDENTITY:
            cfg[section].pop(key, None)
        if cfg.get("fluctuation") == _DEFAULTS["fluctuation"]:
            del cfg["fluctuation"]  # the default: the same runs as a study without the section
        return json.dumps(cfg, sort_keys=True, separators=(",", ":"))

    def fingerprint(self) -> str:
        """SHA-256 of :meth:`canonical`: identifies the study in a results folder."""
        return hashlib.sha256(self.canonical().encode()).hexdigest()

    # ------------------------------------------------------------------ sampling
    def run_seeds(self) -> np.ndarray:
        """The per-run seeds (int64, 63 bits), from ``SeedSequence(seed).spawn(runs)``."""
        children = np.random.SeedSequence(self.seed).spawn(self.n_runs)
        return np.array([_seed63(c) for c in children], dtype=np.int64)

    def samples(self) -> dict[str, np.ndarray]:
        """Every input's value for every run: name -> array of length ``runs``."""
        n = self.n_runs
        out: dict[str, np.ndarray] = {}
        if self.plan == "grid":
            axes = [d for d in self.dispersions.values() if d.kind != "fixed"]
            idx = np.indices([len(d.values) for d in axes]).reshape(len(axes), n) if axes else ()
            for row, d in zip(idx, axes, strict=True):
                out[d.name] = np.asarray(d.values, dtype=_dtype(d))[row]
        elif self.plan == "lhs":
            axes = [d for d in self.dispersions.values() if d.kind != "fixed"]
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=LHS_SPAWN_KEY))
            if axes:
                u = qmc.LatinHypercube(d=len(axes), rng=rng).random(n)
                for j, d in enumerate(axes):
                    out[d.name] = d.from_unit(u[:, j])
        else:  # random: run i's inputs from a grandchild of run i's SeedSequence child
            axes = [d for d in self.dispersions.values() if d.kind != "fixed"]
            children = np.random.SeedSequence(self.seed).spawn(n)
            u = np.array([np.random.default_rng(c.spawn(1)[0]).random(len(axes)) for c in children]).reshape(
                n, len(axes)
            )
            for j, d in enumerate(axes):
                out[d.name] = d.from_unit(u[:, j])
        for name, d in self.dispersions.items():
            if d.kind == "fixed":
                out[name] = np.full(n, d.values[0], dtype=_dtype(d))
        # each distinct CG offset builds (and caches) its own JSBSim aircraft: sample it on a
        # 1 mm lattice, and store the value that is flown
        out["cg_offset_m"] = np.round(np.asarray(out["cg_offset_m"], dtype=float) / CG_RESOLUTION_M) * CG_RESOLUTION_M
        return {k: out[k] for k in INPUTS}

    def specs(self) -> list[dict]:
        """Picklable run specifications, one per run, for :func:`hsv_jsbsim.batch.runner.run_one`."""
        samples = self.samples()
        seeds = self.run_seeds()
        base = {
            "vehicle": self.config["study"]["vehicle"],
            "duration_s": self.config["simulation"]["duration_s"],
            "dt_s": self.config["simulation"]["dt_s"],
            "assumptions": self.config["simulation"]["assumptions"],
            "save_history": self.save_histories,
            "fluctuation_amplitude": self.config["fluctuation"]["amplitude"],
        }
        specs = []
        for i in range(self.n_runs):
            s = dict(base, run_id=i, seed=int(seeds[i]))
            for k in INPUTS:
                v = samples[k][i]
                s[k] = str(v) if INPUTS[k][0] == "str" else float(v)
            specs.append(s)
        return specs

    def spec(self, run_id: int) -> dict:
        """The specification of one run, to re-run it alone (same seed, same inputs)."""
        if not isinstance(run_id, (int, np.integer)) or not 0 <= run_id < self.n_runs:
            raise InputError(f"run id {run_id!r} is not in this study (0 .. {self.n_runs - 1})")
        return self.specs()[int(run_id)]


def _dtype(d: Dispersion):
    return object if INPUTS[d.name][0] == "str" else float


def _seed63(child: np.random.SeedSequence) -> int:
    w = child.generate_state(2, dtype=np.uint32)
    return int(((int(w[0]) << 32) | int(w[1])) & (2**63 - 1))


# ----------------------------------------------------------------------------- parsing
def load_study(path_or_text, *, check_envelope: bool = True) -> Study:
    """Read and validate a study file (a path, or TOML text containing a newline).

    Raises :class:`InputError` naming the first bad key or value: an unknown section or key, a
    value of the wrong type, an empty list or range, an unknown plan or distribution, a
    distribution or value outside the flight envelope of the vehicle's JSBSim aircraft (when
    ``check_envelope``, see :func:`hsv_jsbsim.batch.envelope.flight_envelope`), a frequency too
    high for the time step.  Side-effect free: it reads the file and writes nothing (the
    envelope comes from data; the aircraft is resolved when the runs start).
    """
    if isinstance(path_or_text, Path) or "\n" not in str(path_or_text):
        path = Path(path_or_text)
        if not path.is_file():
            raise InputError(f"study file {str(path)!r} does not exist")
        source = str(path)
        raw = read_toml(path, where=f"study file {source}")
        text = path.read_text()
    else:
        text, source = str(path_or_text), ""
        try:
            raw = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"study file <text>: not valid TOML: {exc}") from None
    study = parse_study(raw, source_text=text, source_path=source)
    _resolve_vehicle(study, Path(source).parent if source else Path.cwd())
    if check_envelope:
        _check_envelope(study)
    return study


def _resolve_vehicle(study: Study, base: Path) -> None:
    """A vehicle given as a relative path is taken relative to the study file's folder and
    stored as an absolute path (workers may run elsewhere); a vehicle name stays a name."""
    v = study.config["study"]["vehicle"]
    if v in available_vehicles():
        return
    p = Path(v).expanduser()
    if not p.is_absolute():
        p = (base / p) if (base / p).exists() else (Path.cwd() / p)
    if not p.is_file():
        raise InputError(
            f"[study] vehicle {v!r} is neither a vehicle name ({', '.join(available_vehicles())}) nor an existing file"
        )
    study.config["study"]["vehicle"] = str(p.resolve())


def _check_sections(raw: dict) -> dict:
    """The study's sections checked against :data:`_SCHEMA` (unknown sections and keys, value
    types, required keys) with :data:`_DEFAULTS` filled in; ``[dispersions]`` is left to
    :func:`_parse_dispersion`.  The one place the study file's schema is enforced."""
    unknown = sorted(set(raw) - set(_SCHEMA))
    if unknown:
        raise InputError(f"unknown section [{unknown[0]}] in the study file (sections: {', '.join(_SCHEMA)})")
    config: dict = {}
    for section, keys in _SCHEMA.items():
        body = raw.get(section, {})
        if not isinstance(body, dict):
            raise InputError(f"[{section}] must be a table, got {body!r}")
        if keys is None:
            continue
        checked = {}
        for k, v in body.items():
            if k not in keys:
                raise InputError(f"unknown key {k!r} in [{section}] (keys: {', '.join(keys)})")
            checked[k] = _typed(f"[{section}] {k}", v, keys[k])
        for k in _REQUIRED.get(section, ()):
            if k not in body:
                raise InputError(f"[{section}] needs {k!r}")
        config[section] = {**_DEFAULTS.get(section, {}), **checked}
    return config


def _typed(where: str, v, want: type):
    """``v`` checked to be of type ``want`` (float: any finite number, as a float; int: an
    integer, not a bool)."""
    if want is float:
        return _number(where, v)
    if want is int:
        if not isinstance(v, int) or isinstance(v, bool):
            raise InputError(f"{where} must be an integer, got {v!r}")
        return v
    if not isinstance(v, want):
        raise InputError(f"{where} must be a {want.__name__}, got {v!r} ({type(v).__name__})")
    return v


def parse_study(raw: dict, *, source_text: str = "", source_path: str = "") -> Study:
    """Validate a study already read from TOML (a dict of sections); see :func:`load_study`."""
    config = _check_sections(raw)
    st, sim, out = config["study"], config["simulation"], config["outputs"]
    if st["plan"] not in PLANS:
        raise InputError(f"[study] plan {st['plan']!r} is not one of {', '.join(PLANS)}")
    if not 0 <= st["seed"] < 2**63:
        raise InputError(f"[study] seed must be in 0 .. 2**63-1, got {st['seed']!r}")
    if st["retries"] < 0:
        raise InputError(f"[study] retries must be >= 0, got {st['retries']!r}")
    if sim["assumptions"] not in ASSUMPTIONS:
        raise InputError(f"[simulation] assumptions {sim['assumptions']!r} is not one of {', '.join(ASSUMPTIONS)}")
    if sim["duration_s"] <= 0:
        raise InputError(f"[simulation] duration_s must be > 0, got {sim['duration_s']!r}")
    if not 0 < sim["dt_s"] <= 0.05:
        raise InputError(f"[simulation] dt_s must be in (0, 0.05] s, got {sim['dt_s']!r}")
    check_run_length(sim["duration_s"], sim["dt_s"], what="[simulation] duration_s")
    if sim["duration_s"] < 10 * sim["dt_s"]:
        raise InputError(f"[simulation] duration_s={sim['duration_s']!r} is under ten time steps")
    if out["part_rows"] < 1:
        raise InputError(f"[outputs] part_rows must be >= 1, got {out['part_rows']!r}")
    if out["flush_interval_s"] <= 0:
        raise InputError(f"[outputs] flush_interval_s must be > 0, got {out['flush_interval_s']!r}")
    if config["fluctuation"]["amplitude"] not in AMPLITUDES:
        raise InputError(
            f"[fluctuation] amplitude {config['fluctuation']['amplitude']!r} is not one of "
            f"{', '.join(AMPLITUDES)} (peak = p_rms, or rms: peak = sqrt(2) p_rms)"
        )

    disp_raw = raw.get("dispersions", {})
    for k in disp_raw:
        if k not in INPUTS:
            raise InputError(f"unknown key {k!r} in [dispersions] (inputs: {', '.join(INPUTS)})")
        if k in config["nominal"]:
            raise InputError(f"{k!r} is given both in [nominal] and in [dispersions]")
    dispersions = {}
    for name, (_, default) in INPUTS.items():
        if name in disp_raw:
            dispersions[name] = _parse_dispersion(name, disp_raw[name])
        else:
            dispersions[name] = Dispersion(name, "fixed", (config["nominal"].get(name, default),))
    config["dispersions"] = {n: _dispersion_config(d) for n, d in dispersions.items()}
    config["nominal"] = {n: d.values[0] for n, d in dispersions.items() if d.kind == "fixed"}

    varying = [d for d in dispersions.values() if d.kind != "fixed"]
    if st["plan"] == "grid":
        dists = [d.name for d in varying if d.kind == "dist"]
        if dists:
            raise InputError(
                f"[dispersions] {dists[0]} is a distribution, which a full grid "
                f'cannot enumerate: use plan = "lhs" or "random", or a list/range'
            )
        n_grid = math.prod(len(d.values) for d in varying)  # exact (a Python int)
        if n_grid > MAX_RUNS:
            raise InputError(f"[dispersions] the grid has {n_grid} points, more than {MAX_RUNS} runs")
        if "runs" in st and st["runs"] != n_grid:
            raise InputError(f"[study] runs = {st['runs']} but the grid has {n_grid} points (omit runs for a grid)")
        st["runs"] = n_grid
    elif "runs" not in st:
        raise InputError(f"[study] runs is needed for plan = {st['plan']!r}")
    if not 1 <= st["runs"] <= MAX_RUNS:
        raise InputError(f"[study] runs must be from 1 to {MAX_RUNS}, got {st['runs']!r}")

    # physical checks that do not need the aero database
    check_interval(dispersions["prms_scale"], "prms_scale", 0.0, math.inf)
    check_interval(dispersions["freq_hz"], "freq_hz", 1e-9, math.inf)
    check_interval(dispersions["mach"], "mach", 1.0 + 1e-9, math.inf)
    check_interval(dispersions["altitude_m"], "altitude_m", 0.0, MAX_ALTITUDE_M)
    fmax = dispersions["freq_hz"].support()[1]
    if fmax * sim["dt_s"] * 20 > 1:
        raise InputError(
            f"[dispersions] freq_hz up to {fmax!r} Hz needs dt_s <= "
            f"{1 / (20 * fmax):.3g} s (20 steps per period), got {sim['dt_s']!r}"
        )
    for m in dispersions["fluctuation"].values:
        if m not in FLUCTUATION_MODELS:
            raise InputError(f"fluctuation model {m!r} is not one of {', '.join(FLUCTUATION_MODELS)}")
    return Study(
        config=copy.deepcopy(config), dispersions=dispersions, source_text=source_text, source_path=source_path
    )


def _dispersion_config(d: Dispersion) -> dict:
    if d.kind == "dist":
        return {"kind": "dist", "dist": d.dist, **d.params}
    return {"kind": d.kind, "values": list(d.values)}
