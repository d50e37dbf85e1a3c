"""Speed of the JSBSim runs with injected fluctuation moments (hsv_jsbsim.jsbsim.simulation).

Prints, for the same aircraft and the same trimmed run:

* the per-step time of the bare ``fdm.run()`` loop (the baseline, measured in this run),
* the per-step time of the simulation's step loop with the parametric sine and with the
  broadband injection (property-node API, precomputed signals, recording at the default
  stride) and their ratio to the baseline (target: at most 10 % slower),
* the wall time of a 60 s run at dt 1 ms through :func:`hsv_jsbsim.jsbsim.simulation.simulate`
  (target: under 2 s), with the full model and with the paper's assumptions (whose loop also
  computes the per-step compensation);
* first, the time JSBSim takes to load the aircraft (``load_model``) in the compact table text
  of issue 17 against the indented layout of earlier versions, both written from the same
  database into a temporary folder (the same doubles; ``tests/test_jsbsim_tables.py``), loaded
  in alternation, ``--load-repeats`` times each, in process CPU time; the ratio compact /
  indented.

Each loop runs ``--repeats`` segments from the same initial condition, interleaved with the
others; each segment is timed in process CPU time (``time.process_time``: the machine is
shared, and wall time counts the time other processes hold the core) and the fastest segment is
kept.  The 60 s runs are timed in wall time.  Usage::

    python benchmarks/bench_jsbsim.py [--vehicle htv2_like] [--root DIR] [--steps 3000] [--repeats 25]
                                      [--load-repeats 15] [--load-only]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from hsv_jsbsim.jsbsim import fdm as fdm_mod
from hsv_jsbsim.jsbsim import loop as loop_mod
from hsv_jsbsim.jsbsim import simulation as sim
from hsv_jsbsim.jsbsim import trim as trim_mod
from hsv_jsbsim.prms.signals import synthesise


def bench_load(vehicle_name, repeats):
    """Load time of the aircraft in both table layouts (see the module docstring); returns
    ``{layout: (size_bytes, best_s, median_s)}``."""
    from hsv_jsbsim.aero.components import build_default_components
    from hsv_jsbsim.jsbsim import aircraft as jm
    from hsv_jsbsim.vehicle.geometry import load_vehicle

    vehicle = load_vehicle(vehicle_name)
    components = build_default_components(vehicle)
    layouts = {"indented (before issue 17)": False, "compact": True}
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        roots = {}
        for label, compact in layouts.items():
            root = Path(tmp) / ("compact" if compact else "indented")
            xml = jm.write_files(jm.aircraft_files(vehicle, components, compact_tables=compact), root)[0]
            roots[label] = (root, xml.stat().st_size)
        times = {label: [] for label in layouts}
        for _ in range(repeats):
            for label, (root, _) in roots.items():
                t0 = time.process_time()
                fdm = jm.load_aircraft(root, vehicle.name)
                times[label].append(time.process_time() - t0)
                del fdm
    for label, (_, size) in roots.items():
        out[label] = (size, min(times[label]), statistics.median(times[label]))
    (s_old, b_old, m_old), (s_new, b_new, m_new) = out.values()
    print(f"aircraft {vehicle.name}: JSBSim load_model, best of {repeats} interleaved, process CPU time")
    for label, (size, best, med) in out.items():
        print(f"  {label:27s} {size / 1e6:5.2f} MB  best {best * 1e3:6.1f} ms  median {med * 1e3:6.1f} ms")
    print(
        f"  compact / indented: size {s_new / s_old:.3f}, load time best {b_new / b_old:.3f}, "
        f"median {m_new / m_old:.3f}"
    )
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vehicle", default="htv2_like")
    ap.add_argument("--root", default=None)
    ap.add_argument("--steps", type=int, default=3000, help="steps per timed segment")
    ap.add_argument("--repeats", type=int, default=25, help="interleaved segments per loop (fastest kept)")
    ap.add_argument("--altitude", type=float, default=20000.0)
    ap.add_argument("--mach", type=float, default=10.0)
    ap.add_argument("--load-repeats", type=int, default=15, help="loads per table layout (0: skip)")
    ap.add_argument("--load-only", action="store_true", help="only the load-time comparison")
    args = ap.parse_args(argv)
    if args.load_repeats > 0:
        bench_load(args.vehicle, args.load_repeats)
    if args.load_only:
        return

    dt = 0.001
    n = args.steps
    ref = sim.resolve_aircraft(args.vehicle, "full", args.root)
    fdm = fdm_mod.load(ref)
    fdm.set_dt(dt)
    fdm_mod.set_integrators(fdm)
    trim = trim_mod.trim_full(fdm, args.altitude, args.mach, 0.0, False)

    def reset():
        fdm_mod.set_initial_conditions(fdm, args.altitude, args.mach, trim["alpha_trim_deg"], 0.5, 0.0)
        fdm_mod.set_initial_conditions(
            fdm, args.altitude, args.mach, trim["alpha_trim_deg"], 0.5, fdm_mod.arc_pitch_rate(fdm)
        )

    signals = {
        "sine": synthesise({"model": "sine", "freq_hz": 1.0}, n, dt).tolist(),
        "broadband": synthesise({"model": "broadband", "tau_s": 1e-3}, n, dt, seed=1).tolist(),
    }
    stride = sim.default_record_every(dt, 1.0)

    # The injection loops run the whole injection path (read beta, modulate, write both moments,
    # record every `stride` steps, check the divergence limit) with zero coefficients, so the
    # trajectory is the bare loop's exactly: same aircraft, same run, only the overhead differs.
    def coeff_fn(m, h, a):
        return 0.0, 0.0

    def bare():
        reset()
        run = fdm.run
        t0 = time.process_time()
        for _ in range(n):
            run()
        return time.process_time() - t0

    def injected(name):
        reset()
        t0 = time.process_time()
        loop_mod.run_loop(
            fdm,
            n,
            dt,
            g=signals[name],
            parametric=True,
            coeff_fn=coeff_fn,
            update_every=1000,
            beta_limit_rad=1e9,
            record_every=stride,
        )
        return time.process_time() - t0

    times = {"bare": [], "sine": [], "broadband": []}
    for _ in range(args.repeats):
        times["bare"].append(bare())
        times["sine"].append(injected("sine"))
        times["broadband"].append(injected("broadband"))
    best = {k: min(v) / n * 1e6 for k, v in times.items()}
    med = {k: statistics.median(v) / n * 1e6 for k, v in times.items()}
    print(f"aircraft {ref.name} ({ref.xml_path}); {args.repeats} interleaved segments of {n} steps at dt {dt} s")
    print(
        f"bare fdm.run() loop:        best {best['bare']:7.3f} us/step ({1e6 / best['bare']:8.0f} steps/s), "
        f"median {med['bare']:7.3f}"
    )
    for k in ("sine", "broadband"):
        print(
            f"{k + ' injection loop:':27s} best {best[k]:7.3f} us/step ({1e6 / best[k]:8.0f} steps/s), "
            f"median {med[k]:7.3f}; ratio best/best {best[k] / best['bare']:.3f} "
            f"({(best[k] / best['bare'] - 1) * 100:+.1f} %, target <= +10 %)"
        )

    # the full model of the default vehicle departs within a second at 20 km, Mach 10 (its lateral
    # modes are unstable with the vehicle file's SAS gains), so the timing run lifts the limits
    for assumptions, limits in (("full", {"beta_limit_deg": 1e9, "alpha_limit_deg": None}), ("paper", {})):
        t0 = time.perf_counter()
        df = sim.simulate(
            args.vehicle,
            args.altitude,
            args.mach,
            beta0_deg=0.1,
            duration_s=60.0,
            dt_s=dt,
            fluctuation={"model": "sine", "freq_hz": 1.0, "scale": 1.0},
            assumptions=assumptions,
            root_dir=args.root,
            **limits,
        )
        wall = time.perf_counter() - t0
        end = df["time_s"].iloc[-1]
        print(
            f"60 s run at dt 1 ms (simulate, sine, {assumptions}{', limits off' if limits else ''}): "
            f"{wall:.3f} s wall including load and trim (target < 2 s); simulated to {end:.2f} s"
            f"{' (diverged)' if df.attrs['diverged'] else ''}, {len(df)} rows"
        )


if __name__ == "__main__":
    main()
