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
of it.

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
"""

from __future__ import annotations

import contextlib
import copy
import csv
import hashlib
import io
import itertools
import json
import logging
import math
import multiprocessing
import os
import re
import signal
import threading
import time
import types
import typing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from mtvsim import __version__
from mtvsim.core.errors import InputError
from mtvsim.io.log import WriterLock
from mtvsim.io.mission import Mission, MissionError, parse_mission
from mtvsim.io.yamlfile import YamlError, load_yaml
from mtvsim.sim.summary import LegResult, RunSummary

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
    "run_campaign",
]

INDEX_NAME = "index.csv"
"""The campaign index inside the output folder."""
MANIFEST_NAME = "campaign.json"
"""The campaign's description inside the output folder (columns, parameters, fingerprint)."""

NONDETERMINISTIC_COLUMNS = ("wall_time_s", "realtime_factor", "planner_cpu_s", "mpc_cpu_s")
"""Wall-clock figures [s], [-]: always in the index (last), never equal between repeats."""

DEFAULT_METRICS = (
    "sim_time_s",
    "path_length_m",
    "cross_track_rms_m",
    "min_water_under_keel_m",
    "min_contact_separation_m",
)
"""Metrics collected when the campaign file gives none."""

_FIXED_COLUMNS = ("run", "seed", "status", "reason", "log")
_RETRY_PREFIXES = ("exception:", "timeout:", "worker:")
"""A row whose reason starts with one of these failed for the run's sake, not the mission's:
``--resume`` runs it again."""
_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_TOKEN_RE = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[\d+\])*)")


# --------------------------------------------------------------------------------------------
# Errors


class CampaignError(InputError):
    """A campaign file that cannot be used.

    Attributes
    ----------
    problems : list of str
        One line per problem, ``"<file>: <field path>: <what is wrong>; <how to fix>"``;
        ``str(error)`` is the first plus ``"(and N more)"``.
    """

    def __init__(self, problems: list[str]) -> None:
        problems = [" ".join(str(p).split()) for p in problems] or ["campaign: invalid"]
        self.problems = problems
        more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
        super().__init__(problems[0] + more)


class RunTimeout(Exception):
    """A run that exceeded its wall-clock limit."""


# --------------------------------------------------------------------------------------------
# The campaign file schema


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False)


class _Parameter(_Model):
    path: Annotated[str, Field(min_length=1)]
    """Dotted path of the mission key to vary, e.g. ``contacts[0].course_deg``."""
    modulo: Annotated[float, Field(gt=0.0)] | None = None
    """Wrap each value into ``[0, modulo)`` (e.g. 360 for a compass angle); default none."""
    decimals: Annotated[int, Field(ge=0)] | None = None
    """Round each drawn number to this many decimals; default none (full precision)."""

    random: ClassVar[bool] = True
    """Whether the parameter is drawn at random (False for grids)."""

    def draw(self, rng: np.random.Generator) -> Any:  # pragma: no cover - overridden
        raise NotImplementedError


class Uniform(_Parameter):
    """``distribution: uniform``: a number uniform in ``[low, high)``."""

    distribution: Literal["uniform"]
    low: float
    high: float

    @model_validator(mode="after")
    def _order(self) -> Uniform:
        if not self.high > self.low:
            raise ValueError(f"high ({self.high:g}) must be greater than low ({self.low:g})")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        return float(rng.uniform(self.low, self.high))


class Normal(_Parameter):
    """``distribution: normal``: ``mean`` ± ``std``, clipped to ``[low, high]`` if given."""

    distribution: Literal["normal"]
    mean: float
    std: Annotated[float, Field(ge=0.0)]
    low: float | None = None
    high: float | None = None

    @model_validator(mode="after")
    def _order(self) -> Normal:
        if self.low is not None and self.high is not None and not self.high > self.low:
            raise ValueError(f"high ({self.high:g}) must be greater than low ({self.low:g})")
        return self

    def draw(self, rng: np.random.Generator) -> float:
        value = float(rng.normal(self.mean, self.std))
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        return float(min(max(value, lo), hi))


class Choice(_Parameter):
    """``distribution: choice``: one of ``values`` (with optional ``weights``)."""

    distribution: Literal["choice"]
    values: Annotated[list[Any], Field(min_length=1)]
    weights: list[Annotated[float, Field(ge=0.0)]] | None = None

    @model_validator(mode="after")
    def _weights(self) -> Choice:
        if self.weights is not None:
            if len(self.weights) != len(self.values):
                raise ValueError(
                    f"weights has {len(self.weights)} entries but values has "
                    f"{len(self.values)}; give one weight per value"
                )
            if sum(self.weights) <= 0.0:
                raise ValueError("weights sum to 0; give at least one positive weight")
        return self

    def draw(self, rng: np.random.Generator) -> Any:
        p = None
        if self.weights is not None:
            w = np.asarray(self.weights, dtype=float)
            p = w / w.sum()
        return copy.deepcopy(self.values[int(rng.choice(len(self.values), p=p))])


class Grid(_Parameter):
    """``distribution: grid``: every one of ``values``, crossed with the other grids."""

    distribution: Literal["grid"]
    values: Annotated[list[Any], Field(min_length=1)]

    random: ClassVar[bool] = False


Parameter = Annotated[Uniform | Normal | Choice | Grid, Field(discriminator="distribution")]


class CampaignFile(_Model):
    """The campaign file as written (see the module docstring)."""

    campaign: Annotated[str, Field(min_length=1)] | None = None
    """Campaign name; default the campaign file's stem."""
    mission: str | dict[str, Any]
    """Required. The base mission: a path (relative to the campaign file) or a mapping."""
    runs: Annotated[int, Field(ge=1)] | None = None
    """Number of runs; default the number of grid combinations (required without grids)."""
    seed: Annotated[int, Field(ge=0)]
    """Required. Master seed of ``numpy.random.SeedSequence``."""
    parameters: dict[str, Parameter] = Field(default_factory=dict)
    """Name → distribution over one mission key; default none (repeats of the base)."""
    metrics: list[Annotated[str, Field(min_length=1)]] = Field(
        default_factory=lambda: list(DEFAULT_METRICS)
    )
    """Run-summary keys to collect (``replans.replan``, ``legs[0].time_s`` reach inside)."""
    timeout_s: Annotated[float, Field(gt=0.0)] | None = None
    """Wall-clock limit per run [s]; default none. ``--timeout-s`` overrides it."""


# --------------------------------------------------------------------------------------------
# Dotted paths


def parse_path(text: str) -> tuple[str | int, ...]:
    """Split a dotted path into keys and list indices.

    Parameters
    ----------
    text : str
        E.g. ``"contacts[0].course_deg"``.

    Returns
    -------
    tuple
        E.g. ``("contacts", 0, "course_deg")``.

    Raises
    ------
    InputError
        If the text is not ``key[.key|[index]]...``.
    """
    out: list[str | int] = []
    for part in text.split("."):
        m = _TOKEN_RE.fullmatch(part)
        if not m:
            raise InputError(
                f"{text!r} is not a dotted path; write keys separated by dots with list"
                " indices in brackets, e.g. contacts[0].course_deg"
            )
        out.append(m.group(1))
        out.extend(int(i) for i in re.findall(r"\[(\d+)\]", m.group(2)))
    return tuple(out)


def _path_text(tokens: Sequence[str | int]) -> str:
    text = ""
    for t in tokens:
        text += f"[{t}]" if isinstance(t, int) else (f".{t}" if text else t)
    return text


def _unwrap(annotation: Any) -> Any:
    """The type inside ``Annotated[...]`` and ``X | None``."""
    while True:
        origin = typing.get_origin(annotation)
        if origin is Annotated:
            annotation = typing.get_args(annotation)[0]
            continue
        if origin in (typing.Union, types.UnionType):
            args = [a for a in typing.get_args(annotation) if a is not type(None)]
            if len(args) == 1:
                annotation = args[0]
                continue
        return annotation


def _is_model(t: Any) -> bool:
    return isinstance(t, type) and issubclass(t, BaseModel)


def _resolve_path(tokens: tuple[str | int, ...], base: dict[str, Any]) -> Any:
    """The schema type at ``tokens`` inside :class:`Mission`; raise ``ValueError`` if none.

    Keys are checked against the schema (so keys with defaults that the base mission does not
    write are fine); list indices against the base mission's lists.
    """
    current: Any = Mission
    data: Any = base
    for depth, tok in enumerate(tokens):
        here = _path_text(tokens[:depth]) or "the mission"
        current = _unwrap(current)
        if isinstance(tok, int):
            if typing.get_origin(current) is not list:
                raise ValueError(f"{here} is not a list; remove [{tok}]")
            items = data if isinstance(data, list) else []
            if tok >= len(items):
                have = f"only {here}[0]..{here}[{len(items) - 1}]" if items else f"no {here}"
                raise ValueError(
                    f"the base mission has {have}; use an index below {len(items)}"
                    f" or add the entry to the base mission"
                )
            current = typing.get_args(current)[0]
            data = items[tok]
            continue
        if not _is_model(current):
            raise ValueError(f"{here} has no keys; {tok!r} names nothing there")
        fields = current.model_fields
        if tok not in fields:
            import difflib

            match = difflib.get_close_matches(tok, list(fields), n=1, cutoff=0.6)
            hint = f"did you mean {match[0]!r}?" if match else f"keys: {', '.join(fields)}"
            raise ValueError(f"{_path_text(tokens[: depth + 1])} names no key; {hint}")
        current = fields[tok].annotation
        data = data.get(tok) if isinstance(data, dict) else None
    return _unwrap(current)


def _leaf_kind(t: Any) -> str:
    if t is bool:
        return "bool"
    if t is int:
        return "integer"
    if t is float:
        return "number"
    if typing.get_origin(t) is Literal:
        return "literal"
    if t is str:
        return "text"
    return "other"


def _set_path(data: dict[str, Any], tokens: tuple[str | int, ...], value: Any) -> None:
    """Set ``value`` at ``tokens`` in nested mission data, creating missing sections."""
    node: Any = data
    for i, tok in enumerate(tokens[:-1]):
        nxt = tokens[i + 1]
        if isinstance(tok, int):
            node = node[tok]
            continue
        if not isinstance(node.get(tok), dict | list):
            node[tok] = [] if isinstance(nxt, int) else {}
        node = node[tok]
    node[tokens[-1]] = value


# --------------------------------------------------------------------------------------------
# Metric columns


def _metric_columns(metrics: Sequence[str], n_legs: int) -> tuple[list[str], list[str]]:
    """(columns, problems) for the requested metric names; wall-clock ones are dropped."""
    columns: list[str] = []
    problems: list[str] = []
    summary_fields = list(RunSummary.__dataclass_fields__)
    leg_fields = [f for f in LegResult.__dataclass_fields__ if f != "name"]
    replan_kinds = list(RunSummary(status="", reason=None, legs=[]).replans)
    try:  # the runner counts more kinds of plans than the summary's default dict
        from mtvsim.sim.runner import PLAN_KINDS

        replan_kinds += [k for k in PLAN_KINDS if k not in replan_kinds]
    except ImportError:  # pragma: no cover - a runner without PLAN_KINDS
        pass

    def add(col: str) -> None:
        if (
            col not in columns
            and col not in _FIXED_COLUMNS
            and col not in (NONDETERMINISTIC_COLUMNS)
        ):
            columns.append(col)

    for i, name in enumerate(metrics):
        try:
            tokens = parse_path(name)
        except InputError as exc:
            problems.append(f"metrics[{i}]: {exc}")
            continue
        head = tokens[0]
        if head not in summary_fields:
            import difflib

            match = difflib.get_close_matches(str(head), summary_fields, n=1, cutoff=0.6)
            hint = f"did you mean {match[0]!r}?" if match else f"keys: {', '.join(summary_fields)}"
            problems.append(f"metrics[{i}]: {name!r} is not a run-summary key; {hint}")
            continue
        if head == "replans":
            if len(tokens) == 1:
                for k in replan_kinds:
                    add(f"replans.{k}")
            elif len(tokens) == 2 and tokens[1] in replan_kinds:
                add(name)
            else:
                problems.append(
                    f"metrics[{i}]: {name!r}: replans has keys {', '.join(replan_kinds)}"
                )
        elif head == "legs":
            if len(tokens) == 1:
                for j in range(n_legs):
                    for f in leg_fields:
                        add(f"legs[{j}].{f}")
            elif (
                len(tokens) == 3
                and isinstance(tokens[1], int)
                and tokens[2] in leg_fields
                and tokens[1] < n_legs
            ):
                add(name)
            else:
                problems.append(
                    f"metrics[{i}]: {name!r}: write legs[j].<key> with j below {n_legs} and key"
                    f" one of {', '.join(leg_fields)}"
                )
        elif len(tokens) > 1:
            problems.append(f"metrics[{i}]: {name!r}: {head} has no keys inside; write {head}")
        else:
            add(name)
    return columns, problems


def _metric_value(summary: dict[str, Any], column: str) -> Any:
    node: Any = summary
    for tok in parse_path(column):
        try:
            node = node[tok]
        except (KeyError, IndexError, TypeError):
            return None
    return node


# --------------------------------------------------------------------------------------------
# The validated campaign


@dataclass(frozen=True)
class RunSpec:
    """One run's inputs.

    Attributes
    ----------
    index : int
        Run index ``i`` (0-based).
    seed : int
        The run's seed (uint32 from its SeedSequence).
    values : dict
        Parameter name → the value put into the mission (mission file units).
    mission_text : str
        The generated mission file (YAML), as it is logged.
    """

    index: int
    seed: int
    values: dict[str, Any]
    mission_text: str


@dataclass
class Campaign:
    """A validated campaign: build it with :func:`load_campaign` or :func:`parse_campaign`.

    Attributes
    ----------
    name : str
        Campaign name.
    source : str
        Where the campaign file came from.
    runs : int
        Number of runs.
    seed : int
        Master seed.
    parameters : dict
        Name → parameter model (``Uniform``, ``Normal``, ``Choice``, ``Grid``).
    metric_columns : list of str
        Metric columns of the index, in order (wall-clock columns excluded).
    timeout_s : float or None
        Default per-run wall-clock limit [s].
    base : dict
        The base mission as data (file units).
    base_dir : Path
        Folder that relative paths in the base mission are read from.
    base_text : str
        The base mission as YAML text.
    """

    name: str
    source: str
    runs: int
    seed: int
    parameters: dict[str, Any]
    metric_columns: list[str]
    timeout_s: float | None
    base: dict[str, Any]
    base_dir: Path
    base_text: str
    _paths: dict[str, tuple[str | int, ...]] = field(default_factory=dict, repr=False)

    @property
    def columns(self) -> list[str]:
        """Every column of the index, in order."""
        return [
            *_FIXED_COLUMNS,
            *self.parameters,
            *self.metric_columns,
            *NONDETERMINISTIC_COLUMNS,
        ]

    @property
    def grid_combinations(self) -> list[tuple[Any, ...]]:
        """Values of the grid parameters (in order), one tuple per combination."""
        grids = [p.values for p in self.parameters.values() if not p.random]
        return list(itertools.product(*grids))

    def seed_sequence(self, index: int) -> np.random.SeedSequence:
        """Run ``index``'s SeedSequence, equal to ``SeedSequence(seed).spawn(runs)[index]``."""
        return np.random.SeedSequence(self.seed, spawn_key=(index,))

    def spec(self, index: int) -> RunSpec:
        """The inputs of run ``index``: parameter values, seed and mission text."""
        draws_ss, seed_ss = self.seed_sequence(index).spawn(2)
        rng = np.random.default_rng(draws_ss)
        run_seed = int(seed_ss.generate_state(1, np.uint32)[0])
        combos = self.grid_combinations
        # A draw that puts a contact's start or scripted track in water shallower than its
        # draft (or on land) is drawn again from the same generator (the first draw of a run
        # that keeps to the water is unchanged): campaigns draw only tracks in water.
        for _attempt in range(_WATER_REDRAWS):
            combo = iter(combos[index % len(combos)])
            data = copy.deepcopy(self.base)
            values: dict[str, Any] = {}
            for name, p in self.parameters.items():
                value = p.draw(rng) if p.random else copy.deepcopy(next(combo))
                value = _finish_value(value, p)
                values[name] = value
                _set_path(data, self._paths[name], value)
            if _contacts_in_water(data, self.base_dir):
                break
        data["mission"] = f"{self.base.get('mission', self.name)}-run{index:04d}"
        data["seed"] = run_seed
        text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=100)
        return RunSpec(index, run_seed, values, text)

    def mission(self, spec: RunSpec) -> Mission:
        """Parse a run's generated mission (raises :class:`MissionError`)."""
        return parse_mission(
            spec.mission_text, source=self._run_source(spec.index), base_dir=self.base_dir
        )

    def _run_source(self, index: int) -> str:
        return f"{self.source} run {index}"

    def fingerprint(self) -> str:
        """A hash of everything that decides the runs' inputs (not the timeout)."""
        doc = {
            "runs": self.runs,
            "seed": self.seed,
            "parameters": {k: p.model_dump(mode="json") for k, p in self.parameters.items()},
            "metrics": self.metric_columns,
            "base": self.base,
            "base_dir": str(self.base_dir),
        }
        blob = json.dumps(doc, sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()[:16]


_WATER_REDRAWS = 100
"""Draws of a run's parameters tried before its contacts' tracks are left as drawn (the run
then fails validation with the contact named)."""


def _contacts_in_water(data: dict[str, Any], base_dir: Any) -> bool:
    """Whether every contact of a drawn mission starts, and keeps its scripted track, in water
    at least its draft deep on the mission's map (True when that cannot be told here: the
    mission's own validation reports it)."""
    if not data.get("contacts"):
        return True
    try:
        from mtvsim.io.mission import contact_track_problem
        from mtvsim.world.bathymetry import load_bathymetry

        mission = parse_mission(yaml.safe_dump(data, sort_keys=False), base_dir=base_dir)
        grid = load_bathymetry(mission.bathymetry)
    except Exception:  # a malformed draw is reported by the run itself
        return True
    return not any(contact_track_problem(c, grid) for c in mission.contacts)


def _finish_value(value: Any, p: Any) -> Any:
    if isinstance(value, float | np.floating) or (
        isinstance(value, int) and not isinstance(value, bool) and p.modulo is not None
    ):
        value = float(value)
        if p.modulo is not None:
            value = value % p.modulo
            if value >= p.modulo:  # -1e-17 % 360 == 360.0 in floating point
                value = 0.0
        if p.decimals is not None:
            value = round(value, p.decimals)
            if p.modulo is not None and value >= p.modulo:
                value = 0.0
    return value


# --------------------------------------------------------------------------------------------
# Loading


def _format_pydantic(exc: ValidationError, source: str) -> list[str]:
    out = []
    for err in exc.errors():
        loc = _path_text(
            [p for p in err["loc"] if p not in ("uniform", "normal", "choice", "grid")]
        )
        loc = loc or "campaign"
        kind = err["type"]
        if kind == "missing":
            msg = f"required key is missing; add {err['loc'][-1]}: ..."
        elif kind == "extra_forbidden":
            msg = "unknown key; remove it (see the campaign file format in mtvsim.sim.campaign)"
        elif kind in ("union_tag_not_found", "union_tag_invalid"):
            msg = "distribution must be one of uniform, normal, choice, grid"
        else:
            m = str(err.get("ctx", {}).get("error", err["msg"]))
            msg = m[:1].lower() + m[1:]
        line = f"{source}: {loc}: {msg}"
        if line not in out:
            out.append(line)
    return out


def _read_yaml(text: str, source: str, what: str) -> dict[str, Any]:
    try:
        data = load_yaml(text, source)  # the strict loader: size, depth, aliases, keys
    except YamlError as exc:
        where = f" {exc.where}" if exc.where else ""
        problem = exc.problem
        if "'['" in problem:
            problem += ' (quote a path with [i] inside {...} or [...], e.g. "contacts[0].east_m")'
        raise CampaignError([f"{source}: YAML error{where}: {problem}"]) from None
    if not isinstance(data, dict):
        raise CampaignError([f"{source}: the {what} must be a mapping of keys"])
    return data


def parse_campaign(
    text: str, source: str = "<string>", base_dir: str | Path | None = None
) -> Campaign:
    """Parse and validate campaign file text, and every mission it generates.

    Parameters
    ----------
    text : str
        The campaign file (YAML).
    source : str
        Name for messages (the path); its stem is the default campaign name.
    base_dir : path, optional
        Folder the base mission's path (and inline paths) are read from; default the folder
        of ``source``.

    Returns
    -------
    Campaign

    Raises
    ------
    CampaignError
        A bad campaign file, a path that names no mission key, a bad base mission, or a
        generated mission that does not validate (``"<file> run 7: <field>: ..."``).
    """
    data = _read_yaml(text, source, "campaign file")
    try:
        cf = CampaignFile.model_validate(data)
    except ValidationError as exc:
        raise CampaignError(_format_pydantic(exc, source)) from None
    if base_dir is None:
        base_dir = Path(source).parent if source != "<string>" else Path.cwd()
    base_dir = Path(base_dir).resolve()

    # The base mission: inline or a file relative to the campaign file.
    if isinstance(cf.mission, str):
        mpath = Path(cf.mission).expanduser()
        mpath = (mpath if mpath.is_absolute() else base_dir / mpath).resolve()
        if not mpath.is_file():
            raise CampaignError(
                [
                    f"{source}: mission: {mpath} not found; give the base mission's path relative"
                    " to the campaign file, or write it inline"
                ]
            )
        base_text = mpath.read_text(encoding="utf-8")
        base_source, mission_dir = str(mpath), mpath.resolve().parent
    else:
        base_text = yaml.safe_dump(cf.mission, sort_keys=False)
        base_source, mission_dir = f"{source}: mission", base_dir
    try:
        base_mission = parse_mission(base_text, source=base_source, base_dir=mission_dir)
    except MissionError as exc:
        raise CampaignError(exc.problems) from None
    base = _read_yaml(base_text, base_source, "base mission")

    problems: list[str] = []
    paths: dict[str, tuple[str | int, ...]] = {}
    for name, p in cf.parameters.items():
        where = f"{source}: parameters.{name}"
        if not _NAME_RE.match(name) or name in _FIXED_COLUMNS:
            problems.append(
                f"{where}: the name must be a plain word (letters, digits, _) and not one of"
                f" {', '.join(_FIXED_COLUMNS)}; rename it"
            )
            continue
        try:
            tokens = parse_path(p.path)
            leaf = _resolve_path(tokens, base)
        except (InputError, ValueError) as exc:
            problems.append(f"{where}.path: {p.path!r}: {exc}")
            continue
        if tokens in (("seed",), ("mission",)):
            problems.append(
                f"{where}.path: {p.path} is set by the campaign itself (each run's seed and name);"
                " remove this parameter"
            )
            continue
        if tokens in paths.values():
            problems.append(f"{where}.path: {p.path} is varied by another parameter; keep one")
            continue
        kind = _leaf_kind(leaf)
        if p.random and isinstance(p, Uniform | Normal) and kind != "number":
            what = {
                "integer": "a whole number",
                "literal": "one of a set of words",
                "bool": "true or false",
                "text": "text",
            }.get(kind, "not a single number")
            problems.append(
                f"{where}: {p.path} takes {what}; use distribution: choice or grid for it"
            )
            continue
        if kind == "literal" and isinstance(p, Choice | Grid):
            allowed = typing.get_args(leaf)
            bad = [v for v in p.values if v not in allowed]
            if bad:
                problems.append(
                    f"{where}.values: {bad[0]!r} is not allowed for {p.path}; use one of"
                    f" {', '.join(map(str, allowed))}"
                )
                continue
        paths[name] = tokens

    metric_columns, metric_problems = _metric_columns(cf.metrics, len(base_mission.legs))
    problems += [f"{source}: {p}" for p in metric_problems]
    clash = [m for m in metric_columns if m in cf.parameters]
    problems += [f"{source}: parameters.{m}: the name is also a metric; rename it" for m in clash]

    n_combos = math.prod(len(p.values) for p in cf.parameters.values() if not p.random)
    runs = cf.runs
    if runs is None:
        if not any(not p.random for p in cf.parameters.values()):
            problems.append(f"{source}: runs: required key is missing; add runs: <number>")
        runs = n_combos
    elif runs % n_combos:
        lo = max(n_combos, runs - runs % n_combos)
        problems.append(
            f"{source}: runs: {runs} is not a multiple of the {n_combos} grid combinations;"
            f" use {lo} or {lo + n_combos}"
        )
    if problems:
        raise CampaignError(problems)

    name = cf.campaign or (Path(source).stem if source != "<string>" else "campaign")
    campaign = Campaign(
        name=name,
        source=source,
        runs=int(runs),
        seed=cf.seed,
        parameters=dict(cf.parameters),
        metric_columns=metric_columns,
        timeout_s=cf.timeout_s,
        base=base,
        base_dir=mission_dir,
        base_text=base_text,
        _paths=paths,
    )
    # Every generated mission must validate before anything runs.
    run_problems: list[str] = []
    for i in range(campaign.runs):
        try:
            campaign.mission(campaign.spec(i))
        except MissionError as exc:
            run_problems.extend(exc.problems)
    if run_problems:
        raise CampaignError(run_problems)
    return campaign


def load_campaign(path: str | Path) -> Campaign:
    """Read and validate a campaign file (see :func:`parse_campaign`).

    Raises
    ------
    CampaignError
        When the file is missing or has any problem.
    """
    path = Path(path)
    if not path.is_file():
        raise CampaignError([f"{path}: campaign file not found; check the path"])
    text = path.read_text(encoding="utf-8")
    return parse_campaign(text, source=str(path), base_dir=path.resolve().parent)


# --------------------------------------------------------------------------------------------
# One run (executed in a worker)


@dataclass(frozen=True)
class RunTask:
    """What a worker needs for one run (picklable).

    Attributes
    ----------
    index, seed : int
        Run index and seed.
    mission_text, source, base_dir : str
        The generated mission, its name for messages, the folder for its relative paths.
    log_path : str
        HDF5 log to write.
    timeout_s : float or None
        Wall-clock limit [s].
    run_fn : callable or None
        ``run_fn(mission, log_path, *, seed, progress) -> RunSummary | dict``; None = the real
        :func:`mtvsim.sim.runner.run_mission`. Must be importable by the workers.
    """

    index: int
    seed: int
    mission_text: str
    source: str
    base_dir: str
    log_path: str
    timeout_s: float | None = None
    run_fn: Callable[..., Any] | None = None


def execute_run(task: RunTask) -> dict[str, Any]:
    """Run one campaign run; never raises for a failing run.

    Returns
    -------
    dict
        ``{"run", "status", "reason", "summary"}``: the summary dict (``RunSummary.to_dict()``
        form) or None; ``status`` ``complete``/``failed`` from the run, ``failed`` with a
        reason ``"exception: ..."`` or ``"timeout: ..."`` when the run raised or ran too long,
        ``interrupted`` when it was interrupted (not a result).
    """
    out: dict[str, Any] = {"run": task.index, "summary": None}
    try:
        mission = parse_mission(task.mission_text, source=task.source, base_dir=task.base_dir)
        run_fn = task.run_fn
        if run_fn is None:
            from mtvsim.sim.runner import run_mission as run_fn
        with _deadline(task.timeout_s) as progress:
            result = run_fn(mission, task.log_path, seed=task.seed, progress=progress)
        summary = result.to_dict() if hasattr(result, "to_dict") else dict(result)
        out.update(status=summary.get("status", "failed"), reason=summary.get("reason"))
        out["summary"] = summary
    except RunTimeout as exc:
        out.update(status="failed", reason=f"timeout: {exc}")
    except KeyboardInterrupt:
        out.update(status="interrupted", reason="interrupted")
    except Exception as exc:
        text = " ".join(str(exc).split())
        out.update(status="failed", reason=f"exception: {type(exc).__name__}: {text}")
    return out


@contextlib.contextmanager
def _deadline(timeout_s: float | None) -> Iterator[Callable[[Any], None] | None]:
    """A progress callback that raises :class:`RunTimeout` past the limit.

    In a process's main thread (the process pool) a SIGALRM timer backs it up, so that a run
    stuck between progress reports is stopped too; Dask runs tasks in threads, where only the
    callback works.
    """
    if timeout_s is None:
        yield None
        return
    t_end = time.monotonic() + timeout_s
    message = f"the run took longer than {timeout_s:g} s of wall-clock time (--timeout-s)"

    def check(_progress: Any) -> None:
        if time.monotonic() > t_end:
            raise RunTimeout(message)

    use_alarm = hasattr(signal, "SIGALRM") and threading.current_thread() is threading.main_thread()
    previous = None
    if use_alarm:

        def on_alarm(_signum: int, _frame: Any) -> None:
            raise RunTimeout(message)

        previous = signal.signal(signal.SIGALRM, on_alarm)
        signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        yield check
    finally:
        if use_alarm:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)


def _worker_init(parent_pid: int | None = None) -> None:
    """A run's process leaves Ctrl-C to the parent, and dies with it.

    The parent (the campaign) may be killed with SIGKILL, which it cannot pass on: the process
    asks Linux for SIGKILL when its own parent ends (``PR_SET_PDEATHSIG``; its parent is the
    forkserver, which ends with the campaign), and a watchdog thread checks twice a second
    that the campaign is still there, for the systems without ``prctl``.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with contextlib.suppress(Exception):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG = 1
    if parent_pid is None:
        return
    ppid = os.getppid()

    def watch() -> None:
        while True:
            time.sleep(0.5)
            try:
                os.kill(parent_pid, 0)
                alive = os.getppid() == ppid
            except OSError:
                alive = False
            if not alive:
                os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, name="die-with-the-campaign", daemon=True).start()


class WorkerDied(RuntimeError):
    """A run's process ended without a result (killed, crashed, out of memory)."""


def _child(conn, fn: Callable[..., Any], args: tuple, parent_pid: int) -> None:
    _worker_init(parent_pid)
    try:
        result: Any = ("ok", fn(*args))
    except BaseException as exc:  # sent to the parent, which re-raises it in the Future
        result = ("error", exc)
    try:
        conn.send(result)
    except Exception as exc:  # an unpicklable result or exception
        conn.send(("error", RuntimeError(f"{type(exc).__name__}: {exc}")))
    conn.close()


class _RunProcesses(Executor):
    """At most ``jobs`` runs at a time, each in its own process (forked from a forkserver that
    has imported the runner, so a run starts in milliseconds).

    A process that dies fails only its own run (:class:`WorkerDied`, with the signal or exit
    code); the next run gets a fresh process, so there is no pool to break or rebuild.
    """

    def __init__(self, jobs: int, ctx: Any) -> None:
        self._jobs = jobs
        self._ctx = ctx
        self._queue: list[tuple[Future, Callable[..., Any], tuple]] = []
        self._running: dict[Any, tuple[Any, Any, Future]] = {}  # conn -> (proc, conn, future)
        self._cv = threading.Condition()
        self._shutdown = False
        self._wake_r, self._wake_w = multiprocessing.Pipe(duplex=False)
        self._thread = threading.Thread(target=self._loop, name="campaign-runs", daemon=True)
        self._thread.start()

    def submit(self, fn, /, *args, **kwargs) -> Future:
        if kwargs:
            raise TypeError("keyword arguments are not supported")
        fut: Future = Future()
        with self._cv:
            if self._shutdown:
                raise RuntimeError("cannot submit after shutdown")
            self._queue.append((fut, fn, args))
        self._wake()
        return fut

    def _wake(self) -> None:
        with contextlib.suppress(OSError):
            self._wake_w.send_bytes(b"x")

    def _start_some(self) -> None:
        with self._cv:
            while self._queue and len(self._running) < self._jobs:
                fut, fn, args = self._queue.pop(0)
                if not fut.set_running_or_notify_cancel():
                    continue
                r, w = self._ctx.Pipe(duplex=False)
                proc = self._ctx.Process(
                    target=_child, args=(w, fn, args, os.getpid()), daemon=False
                )
                try:
                    proc.start()
                except Exception as exc:
                    fut.set_exception(exc)
                    continue
                finally:
                    w.close()
                self._running[r] = (proc, r, fut)

    def _loop(self) -> None:
        from multiprocessing.connection import wait

        while True:
            self._start_some()
            with self._cv:
                if self._shutdown and not self._running and not self._queue:
                    return
                conns = list(self._running)
                sentinels = {proc.sentinel: r for r, (proc, _, _) in self._running.items()}
            ready = wait([self._wake_r, *conns, *sentinels], timeout=1.0)
            for obj in ready:
                if obj is self._wake_r:
                    with contextlib.suppress(EOFError, OSError):
                        while self._wake_r.poll():
                            self._wake_r.recv_bytes()
                    continue
                r = obj if obj in self._running else sentinels.get(obj)
                if r is None or r not in self._running:
                    continue
                proc, conn, fut = self._running[r]
                try:
                    kind, value = conn.recv()
                except (EOFError, OSError):
                    proc.join(5)
                    kind, value = "died", proc.exitcode
                proc.join(5)
                with self._cv:
                    self._running.pop(r, None)
                conn.close()
                if kind == "ok":
                    fut.set_result(value)
                elif kind == "error":
                    fut.set_exception(value)
                else:
                    how = (
                        f"killed by signal {-value}"
                        if value is not None and value < 0
                        else f"exit code {value}"
                    )
                    fut.set_exception(WorkerDied(f"the run's process died ({how})"))

    def terminate(self) -> None:
        """Kill every running run's process and cancel the queued ones."""
        with self._cv:
            for fut, _, _ in self._queue:
                fut.cancel()
            self._queue.clear()
            procs = [proc for proc, _, _ in self._running.values()]
        for proc in procs:
            with contextlib.suppress(Exception):
                proc.kill()
        self._wake()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        with self._cv:
            self._shutdown = True
            if cancel_futures:
                for fut, _, _ in self._queue:
                    fut.cancel()
                self._queue.clear()
        self._wake()
        if wait:
            self._thread.join()


# --------------------------------------------------------------------------------------------
# Engines


class _Engine:
    """An executor plus a way to stop its running tasks at once."""

    def __init__(self, executor: Executor, abort: Callable[[], None], label: str) -> None:
        self.executor = executor
        self.abort = abort
        self.label = label


@contextlib.contextmanager
def open_executor(jobs: int | None = None, dask: str | None = None) -> Iterator[_Engine]:
    """An execution engine for campaign runs.

    Parameters
    ----------
    jobs : int, optional
        Worker processes; default the CPU count. With ``dask="local"``, the local cluster's
        number of workers.
    dask : str, optional
        None for the standard library's process pool; ``"local"`` for a ``LocalCluster``
        (processes, one thread each, no dashboard); otherwise the scheduler address
        (``tcp://host:port``).

    Raises
    ------
    InputError
        Bad ``jobs``; Dask not installed; the scheduler cannot be reached.
    """
    jobs = (os.cpu_count() or 1) if jobs is None else int(jobs)
    if jobs < 1:
        raise InputError(f"--jobs: {jobs} is not a positive number of workers; use 1 or more")
    if dask is None:
        methods = multiprocessing.get_all_start_methods()
        ctx = multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")
        if "forkserver" in methods:
            # Imported once in the forkserver, so that each run's process starts warm.
            ctx.set_forkserver_preload(["mtvsim.sim.runner"])
        pool = _RunProcesses(jobs, ctx)
        try:
            yield _Engine(pool, pool.terminate, f"one process per run, {jobs} at a time")
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError(
            "--dask: Dask distributed is not installed; pip install 'mtvsim[dask]'"
        ) from None
    cluster = None
    if dask == "local":
        cluster = LocalCluster(
            n_workers=jobs,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        )
        client = Client(cluster)
        label = f"Dask LocalCluster, {jobs} workers"
    else:
        try:
            client = Client(dask, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise InputError(
                f"--dask: cannot reach the scheduler at {dask!r} ({exc}); give"
                " tcp://host:port of a running dask scheduler, or 'local'"
            ) from None
        label = f"Dask cluster at {dask}"
    executor = client.get_executor(pure=False)

    def abort_dask() -> None:
        executor.shutdown(wait=False)

    try:
        yield _Engine(executor, abort_dask, label)
    finally:
        with contextlib.suppress(Exception):
            executor.shutdown(wait=False)
        client.close()
        if cluster is not None:
            cluster.close()


# --------------------------------------------------------------------------------------------
# The index


def _cell(value: Any) -> str:
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ""
    if isinstance(value, int | str):
        return str(value)
    if isinstance(value, np.generic):
        return _cell(value.item())
    return json.dumps(value, sort_keys=True, separators=(",", ":"))


def _csv_line(values: Sequence[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


def read_index(path: str | Path) -> list[dict[str, str]]:
    """Rows of a campaign index as text, one dict per run, in file order.

    A line cut short by an interruption (wrong number of fields, no run number) is skipped;
    a run recorded twice keeps its last row.

    Parameters
    ----------
    path : path
        ``DIR/index.csv`` or the campaign folder ``DIR``.
    """
    path = Path(path)
    if path.is_dir():
        path = path / INDEX_NAME
    if not path.is_file():
        return []
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = next(reader, None)
        if not header:
            return []
        rows: dict[int, dict[str, str]] = {}
        for values in reader:
            if len(values) != len(header) or not values[0].isdigit():
                continue
            rows[int(values[0])] = dict(zip(header, values, strict=True))
    return list(rows.values())


def deterministic_rows(rows: Sequence[dict[str, str]]) -> list[dict[str, str]]:
    """Rows sorted by run with the wall-clock columns removed (for equality checks)."""
    out = [{k: v for k, v in r.items() if k not in NONDETERMINISTIC_COLUMNS} for r in rows]
    return sorted(out, key=lambda r: int(r["run"]))


def _is_done(row: dict[str, str]) -> bool:
    return row.get("status") in ("complete", "failed") and not (row.get("reason") or "").startswith(
        _RETRY_PREFIXES
    )


def read_manifest(out_dir: str | Path) -> dict[str, Any]:
    """The campaign description written in ``DIR/campaign.json``.

    Raises
    ------
    InputError
        If ``out_dir`` holds no campaign.
    """
    path = Path(out_dir) / MANIFEST_NAME
    if not path.is_file():
        raise InputError(
            f"{out_dir}: no {MANIFEST_NAME} here; give the -o folder of a `mtvsim campaign` run"
        )
    try:
        doc = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{path}: unreadable campaign description ({exc})") from None
    if not isinstance(doc, dict) or doc.get("schema") != "mtvsim-campaign":
        raise InputError(f"{path}: not an mtvsim campaign description")
    return doc


def _manifest(c: Campaign) -> dict[str, Any]:
    return {
        "schema": "mtvsim-campaign",
        "schema_version": 1,
        "mtvsim_version": __version__,
        "campaign": c.name,
        "source": c.source,
        "fingerprint": c.fingerprint(),
        "runs": c.runs,
        "seed": c.seed,
        "seeding": "run i: SeedSequence(seed).spawn(runs)[i]; child 0 draws the parameters, "
        "child 1 gives the run seed (generate_state(1, uint32)[0])",
        "parameters": {
            k: {"path": p.path, **p.model_dump(mode="json", exclude={"path"})}
            for k, p in c.parameters.items()
        },
        "metrics": c.metric_columns,
        "columns": c.columns,
        "nondeterministic_columns": list(NONDETERMINISTIC_COLUMNS),
        "base_mission": c.base_text,
    }


def _rewrite_index(path: Path, columns: Sequence[str], rows: Sequence[dict[str, str]]) -> None:
    tmp = path.with_suffix(".csv.tmp")
    ordered = sorted(rows, key=lambda r: int(r["run"]))
    with tmp.open("w", encoding="utf-8", newline="") as fh:
        fh.write(_csv_line(columns))
        for r in ordered:
            fh.write(_csv_line([r.get(c, "") for c in columns]))
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# The engine loop


@dataclass
class CampaignResult:
    """What a campaign run did.

    Attributes
    ----------
    rows : list of dict
        Every index row (text values), sorted by run.
    ran : list of int
        Runs executed in this call (``--resume`` skips the others).
    skipped : list of int
        Runs already done before this call.
    interrupted : bool
        True when Ctrl-C stopped the campaign (``--resume`` continues it).
    wall_time_s : float
        Wall-clock time of this call [s].
    engine : str
        Which engine ran the runs.
    """

    rows: list[dict[str, str]]
    ran: list[int]
    skipped: list[int]
    interrupted: bool
    wall_time_s: float
    engine: str


def run_campaign(
    campaign: Campaign,
    out_dir: str | Path,
    *,
    jobs: int | None = None,
    dask: str | None = None,
    resume: bool = False,
    timeout_s: float | None = None,
    run_fn: Callable[..., Any] | None = None,
    on_start: Callable[[int, int], None] | None = None,
    on_result: Callable[[dict[str, str]], None] | None = None,
    only: Sequence[int] | None = None,
) -> CampaignResult:
    """Run a campaign's runs on an engine and keep the index.

    Parameters
    ----------
    campaign : Campaign
        The validated campaign.
    out_dir : path
        Output folder: ``index.csv``, ``campaign.json`` and ``runs/run_NNNN.h5``.
    jobs : int, optional
        Workers; default the CPU count.
    dask : str, optional
        ``"local"`` or a scheduler address to run on Dask (see :func:`open_executor`).
    resume : bool
        Keep the runs already done in ``out_dir`` and run only the others. Without it, a
        folder that already holds results is an error.
    timeout_s : float, optional
        Wall-clock limit per run [s]; default the campaign file's ``timeout_s``.
    run_fn : callable, optional
        Replacement for :func:`mtvsim.sim.runner.run_mission` (tests); must be importable by
        the workers.
    on_start : callable, optional
        ``on_start(n_to_run, n_already_done)`` before the first run is submitted.
    on_result : callable, optional
        Called with each finished run's index row, as it finishes.
    only : sequence of int, optional
        Run only these indices (tests, and re-running selected runs).

    Returns
    -------
    CampaignResult

    Raises
    ------
    InputError
        ``out_dir`` holds another campaign, or results without ``resume``; ``LogBusy``:
        another process is running a campaign in ``out_dir`` (its lock ``.campaign.lock``).

    Notes
    -----
    Each run has its own process, started by ``forkserver`` (``spawn`` where there is none),
    never by a bare ``fork`` of this possibly threaded process; a script that calls this
    function must guard its entry point with ``if __name__ == "__main__":``. A run whose
    process dies is recorded ``failed`` (reason ``worker: ...``, run again by ``--resume``)
    and the others go on; the processes die with the campaign (see :func:`_worker_init`).
    """
    t0 = time.perf_counter()
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(
            f"-o {out}: cannot create the folder ({exc.strerror}); choose one you can write to"
        ) from None
    lock = WriterLock(
        out,
        f"campaign {campaign.name!r}",
        lock_path=out / ".campaign.lock",
        what="another mtvsim campaign is running in this folder",
    )
    try:
        return _run_campaign_locked(
            campaign, out, t0, jobs, dask, resume, timeout_s, run_fn, on_start, on_result, only
        )
    finally:
        lock.release()


def _run_campaign_locked(
    campaign, out, t0, jobs, dask, resume, timeout_s, run_fn, on_start, on_result, only
) -> CampaignResult:
    runs_dir = out / "runs"
    index_path = out / INDEX_NAME
    manifest = _manifest(campaign)
    old_rows = read_index(index_path)
    if (out / MANIFEST_NAME).is_file():
        previous = read_manifest(out)
        if previous.get("fingerprint") != manifest["fingerprint"]:
            raise InputError(
                f"-o {out}: holds the results of a different campaign"
                f" ({previous.get('campaign')!r}, fingerprint {previous.get('fingerprint')});"
                " choose another folder"
            )
        if old_rows and not resume:
            raise InputError(
                f"-o {out}: already holds {len(old_rows)} run results; add --resume to continue"
                " the campaign, or choose another folder"
            )
    runs_dir.mkdir(parents=True, exist_ok=True)
    tmp = out / (MANIFEST_NAME + ".tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, out / MANIFEST_NAME)

    columns = campaign.columns
    done = {int(r["run"]): r for r in old_rows if _is_done(r)} if resume else {}
    done = {i: r for i, r in done.items() if i < campaign.runs}
    rows: dict[int, dict[str, str]] = dict(done)
    _rewrite_index(index_path, columns, list(rows.values()))

    wanted = range(campaign.runs) if only is None else sorted(set(only))
    todo = [i for i in wanted if i not in done]
    if on_start is not None:
        on_start(len(todo), len(done))
    timeout_s = campaign.timeout_s if timeout_s is None else timeout_s
    width = max(4, len(str(campaign.runs - 1)))
    specs: dict[int, RunSpec] = {}
    interrupted = False
    ran: list[int] = []
    engine_label = ""
    if todo:
        n_workers = min((os.cpu_count() or 1) if jobs is None else jobs, len(todo))
        with open_executor(n_workers, dask) as engine, index_path.open("a", encoding="utf-8") as fh:
            engine_label = engine.label
            futures: dict[Future, int] = {}
            try:
                for i in todo:
                    spec = campaign.spec(i)
                    specs[i] = spec
                    log = runs_dir / f"run_{i:0{width}d}.h5"
                    task = RunTask(
                        index=i,
                        seed=spec.seed,
                        mission_text=spec.mission_text,
                        source=campaign._run_source(i),
                        base_dir=str(campaign.base_dir),
                        log_path=str(log),
                        timeout_s=timeout_s,
                        run_fn=run_fn,
                    )
                    futures[engine.executor.submit(execute_run, task)] = i
                for fut in as_completed(futures):
                    i = futures[fut]
                    result = _result_of(fut, i)
                    if result["status"] == "interrupted":
                        continue
                    row = _row(campaign, specs[i], result, f"runs/run_{i:0{width}d}.h5")
                    rows[i] = row
                    ran.append(i)
                    fh.write(_csv_line([row.get(c, "") for c in columns]))
                    fh.flush()
                    if on_result is not None:
                        on_result(row)
            except KeyboardInterrupt:
                interrupted = True
                for fut in futures:
                    fut.cancel()
                engine.abort()
            finally:
                fh.flush()
    _rewrite_index(index_path, columns, list(rows.values()))
    return CampaignResult(
        rows=sorted(rows.values(), key=lambda r: int(r["run"])),
        ran=sorted(ran),
        skipped=sorted(done),
        interrupted=interrupted,
        wall_time_s=time.perf_counter() - t0,
        engine=engine_label,
    )


def _result_of(fut: Future, index: int) -> dict[str, Any]:
    try:
        return fut.result()
    except (WorkerDied, BrokenProcessPool) as exc:
        return {
            "run": index,
            "status": "failed",
            "summary": None,
            "reason": f"worker: {exc}",
        }
    except Exception as exc:  # the engine failed to run the task (e.g. a lost Dask worker)
        text = " ".join(str(exc).split())
        return {
            "run": index,
            "status": "failed",
            "summary": None,
            "reason": f"worker: {type(exc).__name__}: {text}",
        }


def _row(c: Campaign, spec: RunSpec, result: dict[str, Any], log: str) -> dict[str, str]:
    summary = result.get("summary") or {}
    row = {
        "run": str(spec.index),
        "seed": str(spec.seed),
        "status": str(result["status"]),
        "reason": _cell(result.get("reason")),
        "log": log,
    }
    for name, value in spec.values.items():
        row[name] = _cell(value)
    for col in (*c.metric_columns, *NONDETERMINISTIC_COLUMNS):
        row[col] = _cell(_metric_value(summary, col))
    return row


# --------------------------------------------------------------------------------------------
# Statistics for the end-of-campaign table and the report


def numeric_column(rows: Sequence[dict[str, str]], name: str) -> np.ndarray:
    """One column as floats (empty or non-numeric cells become NaN; true/false become 1/0)."""
    out = np.full(len(rows), np.nan)
    for k, r in enumerate(rows):
        text = r.get(name, "")
        if text in ("true", "false"):
            out[k] = 1.0 if text == "true" else 0.0
            continue
        try:
            out[k] = float(text)
        except ValueError:
            pass
    return out


def metric_stats(rows: Sequence[dict[str, str]], columns: Sequence[str]) -> list[dict[str, Any]]:
    """Distribution of each numeric column over the runs that have a value.

    Returns
    -------
    list of dict
        ``{"name", "n", "min", "p5", "median", "p95", "max"}`` per column (None when no run
        has a value); percentiles by linear interpolation (numpy's default).
    """
    out = []
    for name in columns:
        v = numeric_column(rows, name)
        v = v[np.isfinite(v)]
        if v.size == 0:
            out.append(
                {
                    "name": name,
                    "n": 0,
                    "min": None,
                    "p5": None,
                    "median": None,
                    "p95": None,
                    "max": None,
                }
            )
            continue
        p5, med, p95 = np.percentile(v, [5.0, 50.0, 95.0])
        out.append(
            {
                "name": name,
                "n": int(v.size),
                "min": float(v.min()),
                "p5": float(p5),
                "median": float(med),
                "p95": float(p95),
                "max": float(v.max()),
            }
        )
    return out


_OUTCOME_CUT = re.compile(r"\s+at t\s*=|:|\(")


def outcome_counts(rows: Sequence[dict[str, str]]) -> dict[str, int]:
    """Number of runs per outcome: ``complete``, or the failure reason's leading words
    (``collision with a contact``, ``grounding``, ``time limit``, ``exception``, ...)."""
    counts: dict[str, int] = {}
    for r in rows:
        if r.get("status") == "complete":
            key = "complete"
        else:
            reason = r.get("reason") or r.get("status") or "failed"
            key = _OUTCOME_CUT.split(reason, maxsplit=1)[0].strip() or "failed"
        counts[key] = counts.get(key, 0) + 1
    return dict(sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
