"""Monte Carlo campaigns: many runs of one mission with varied parameters (issue 8).

A campaign file (YAML) names a base mission, the parameters that vary — each a distribution
over one mission key given by a dotted path (``current.toward_deg``,
``contacts[0].course_deg``) — the number of runs, a master seed and the run-summary metrics to
collect::

    campaign: crossing-contacts          # name; default the file's stem
    mission: ../crossing.yaml            # a path (relative to this file) or an inline mapping
    runs: 100
    seed: 2026                           # master seed
    timeout_s: 120                       # per-run wall-clock limit [s]; default none
    parameters:
      course:   {path: "contacts[0].course_deg", distribution: uniform, low: 240, high: 300}
      speed:    {path: "contacts[0].speed_knots", distribution: normal, mean: 3, std: 0.5,
                 low: 1}                 # normal: optional low/high clip
      toward:   {path: current.toward_deg, distribution: uniform, low: 0, high: 360,
                 modulo: 360, decimals: 1}
      planner:  {path: planner.algorithm, distribution: choice, values: [dstar-lite, astar]}
      cruise:   {path: vehicle.speed_knots, distribution: grid, values: [4, 5]}
    metrics: [min_contact_separation_m, path_length_m, replans.replan, "legs[0].time_s"]

In YAML's bracketed ``{...}`` and ``[...]`` forms a path with ``[i]`` must be quoted, as
above; in block form (``path: contacts[0].course_deg`` on its own line) it need not be.

Values are in the mission file's units (the key says which). Grid parameters form the full
factorial design (the last listed varies fastest); run ``i`` takes combination
``i mod n_combinations`` and ``runs`` (default: the number of combinations) must be a multiple
of it. ``distribution: paired_seed`` (a whole-number key such as ``true_depth_draw.seed``)
gives one seed per replicate ``i // n_combinations``, the same under every combination, so
the grid's settings are compared on the same draws (``missions/campaigns/risk_mc.yaml``).

Reproducibility: run ``i`` owns ``numpy.random.SeedSequence(seed).spawn(runs)[i]``; its first
child draws the parameters (in the order listed), its second gives the run's seed (one uint32).
So a run's inputs and result depend only on the campaign file and ``i``, never on the engine,
the number of workers or the order in which runs finish.

Engines: a :class:`concurrent.futures.ProcessPoolExecutor` (default) or a Dask distributed
cluster through ``client.get_executor()``. Each run writes its own HDF5 log in ``DIR/runs/``
and returns only its summary; the parent appends one row per finished run to
``DIR/index.csv`` and rewrites it sorted by run index at the end.

Index columns: ``run, seed, status, reason, log``, the parameters, the metrics, then the
wall-clock columns :data:`NONDETERMINISTIC_COLUMNS` (``wall_time_s, realtime_factor,
planner_cpu_s, mpc_cpu_s``), which differ between repeats of the same run and are excluded
from reproducibility comparisons (:func:`deterministic_rows`).

Units: positions [m], times [s], angles and speeds in the mission file's units (deg, kn).

The package, one job a module: :mod:`~mtvsim.sim.campaign.schema` (the file's model and its
checks: :func:`parse_campaign`, :func:`load_campaign`), :mod:`~mtvsim.sim.campaign.paths`
(dotted mission paths), :mod:`~mtvsim.sim.campaign.columns` (the index's columns and the
metric names), :mod:`~mtvsim.sim.campaign.design` (design and seeding: :class:`Campaign`,
:class:`RunSpec`), :mod:`~mtvsim.sim.campaign.engines` (process pool and Dask, one run's
faults), :mod:`~mtvsim.sim.campaign.index` (``index.csv`` and ``campaign.json``),
:mod:`~mtvsim.sim.campaign.runs` (:func:`run_campaign`, ``--resume``) and
:mod:`~mtvsim.sim.campaign.statistics` (the tables of the report).
"""

from mtvsim.sim.campaign.columns import DEFAULT_METRICS, NONDETERMINISTIC_COLUMNS
from mtvsim.sim.campaign.design import Campaign, RunSpec
from mtvsim.sim.campaign.engines import RunTask, RunTimeout, WorkerDied, execute_run, open_executor
from mtvsim.sim.campaign.index import (
    INDEX_NAME,
    MANIFEST_NAME,
    deterministic_rows,
    read_index,
    read_manifest,
)
from mtvsim.sim.campaign.paths import parse_path
from mtvsim.sim.campaign.runs import CampaignResult, run_campaign
from mtvsim.sim.campaign.schema import CampaignError, load_campaign, parse_campaign
from mtvsim.sim.campaign.statistics import (
    metric_stats,
    numeric_column,
    outcome_counts,
    report_statistics,
    run_statistics,
)

__all__ = [
    "DEFAULT_METRICS",
    "INDEX_NAME",
    "MANIFEST_NAME",
    "NONDETERMINISTIC_COLUMNS",
    "Campaign",
    "CampaignError",
    "CampaignResult",
    "RunSpec",
    "RunTask",
    "RunTimeout",
    "WorkerDied",
    "deterministic_rows",
    "execute_run",
    "load_campaign",
    "metric_stats",
    "numeric_column",
    "open_executor",
    "outcome_counts",
    "parse_campaign",
    "parse_path",
    "read_index",
    "read_manifest",
    "report_statistics",
    "run_campaign",
    "run_statistics",
]
