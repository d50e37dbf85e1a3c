"""``hsv reproduce``: the stages of Wei & Huang end to end, in order; see
:mod:`hsv_jsbsim.report.document` for the document and :mod:`hsv_jsbsim.report.stages` for
the stages (one module each).

:func:`reproduce` runs :data:`STAGES` into a folder and writes ``report.md`` and
``report.html``.  The stage functions and their helpers stay importable from here, as before.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

from hsv_jsbsim.batch.cluster import Background, SharedCluster, check_workers_option
from hsv_jsbsim.io.files import make_output_dir
from hsv_jsbsim.report.analyses import tongue_scale
from hsv_jsbsim.report.document import Context, Section, run_stages, write_report
from hsv_jsbsim.report.paper import paper_numbers
from hsv_jsbsim.report.stages import conclusions, geometry, jsbsim, mathieu, montecarlo, prms, tables, trajectory
from hsv_jsbsim.report.stages.conclusions import stage_conclusions
from hsv_jsbsim.report.stages.geometry import stage_geometry
from hsv_jsbsim.report.stages.jsbsim import GROWING_BETA0_DEG, _jsbsim_cases, stage_jsbsim
from hsv_jsbsim.report.stages.mathieu import stage_mathieu
from hsv_jsbsim.report.stages.montecarlo import STUDIES_DIR, stage_montecarlo
from hsv_jsbsim.report.stages.prms import stage_prms
from hsv_jsbsim.report.stages.tables import stage_tables
from hsv_jsbsim.report.stages.trajectory import stage_trajectory
from hsv_jsbsim.vehicle.geometry import default_vehicle, load_vehicle

__all__ = [
    "STAGES",
    "CLUSTER_STAGES",
    "reproduce",
    "Context",
    "Section",
    "STUDIES_DIR",
    "GROWING_BETA0_DEG",
    "PAPER_ALTITUDES_M",
    "PAPER_MACH",
    "tongue_scale",
    "_jsbsim_cases",
    "stage_geometry",
    "stage_tables",
    "stage_prms",
    "stage_mathieu",
    "stage_jsbsim",
    "stage_montecarlo",
    "stage_trajectory",
    "stage_conclusions",
]

#: The paper's Tables 1-2 conditions (data/reference/paper_numbers.toml), kept for old callers.
PAPER_ALTITUDES_M = paper_numbers().altitudes_m
PAPER_MACH = paper_numbers().mach

#: (title, stage function) in report order.
STAGES = [
    (geometry.TITLE, stage_geometry),
    (tables.TITLE, stage_tables),
    (prms.TITLE, stage_prms),
    (mathieu.TITLE, stage_mathieu),
    (jsbsim.TITLE, stage_jsbsim),
    (montecarlo.TITLE, stage_montecarlo),
    (trajectory.TITLE, stage_trajectory),
    (conclusions.TITLE, stage_conclusions),
]


#: The stages whose JSBSim runs use the shared local Dask cluster (it closes after the last).
CLUSTER_STAGES = (stage_jsbsim, stage_montecarlo, stage_trajectory)


def _schedule_on_worker(cluster: SharedCluster, vehicle) -> None:
    """:func:`hsv_jsbsim.stability.schedule.schedule_for` of ``vehicle`` designed in a worker of
    ``cluster`` and kept in this process's cache (the same numbers bit for bit:
    ``tests/test_reproduce_parallel.py``).  Only a head start: if it fails, or stage 5 comes
    first, this process designs it itself (an error here is left for that design to raise)."""
    import logging

    from hsv_jsbsim.stability import schedule

    try:
        client = cluster.client(say=False)
        ds = client.submit(schedule.schedule_for, vehicle, pure=False).result()
    except Exception:
        logging.getLogger(__name__).debug("designing the SAS schedule on a worker failed", exc_info=True)
        return
    schedule.remember_schedule(vehicle, ds)


def reproduce(
    out_dir="reproduce_out", quick: bool = False, vehicle=None, *, progress: bool = True, workers: int | None = None
) -> Path:
    """Run every stage of the reproduction into ``out_dir`` (created); return the path of
    ``report.md``.  ``vehicle``: a shipped name or a file (default: the default vehicle).
    ``progress``: a line per stage and the long stages' progress bars on stderr (False: none).
    ``workers``: worker processes of the one local Dask cluster that every stage's JSBSim runs
    share (default: one per core; :class:`hsv_jsbsim.batch.cluster.SharedCluster`): it starts
    in the background with the first stage, runs stage 5's runs in parallel, stage 6's
    Monte Carlo and stage 7's glide and its baseline, and closes while the last stage computes."""
    check_workers_option(workers)
    out = Path(out_dir)
    make_output_dir(out)
    v = default_vehicle() if vehicle is None else load_vehicle(vehicle)
    users = [fn for _, fn in STAGES if fn in CLUSTER_STAGES]
    with contextlib.ExitStack() as stack:
        cluster = None
        if users:  # started now, in the background; closed after the last stage that uses it
            cluster = stack.enter_context(SharedCluster(workers, progress=progress, label="hsv reproduce"))
            # the lateral model's SAS gain schedule (stage 5's predictions need it; seconds) is
            # designed on a worker, idle until stage 5, while stages 1-4 compute here
            Background(_schedule_on_worker, cluster, v)
        ctx = Context(out_dir=out, quick=quick, vehicle=v, progress=progress, cluster=cluster)

        def after(fn):
            if cluster is not None and fn is users[-1]:
                cluster.close(wait=False)  # while the conclusions compute

        sections = run_stages(ctx, STAGES, after_stage=after)
        return write_report(ctx, sections)
