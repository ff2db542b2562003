"""The campaign file: its schema, and the checks that turn it into a :class:`Campaign`
(see :mod:`mtvsim.sim.campaign` for the format)."""

from __future__ import annotations

import copy
import hashlib
import math
import re
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, ClassVar, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, model_validator

from mtvsim.core.errors import InputError
from mtvsim.io.mission import Mission, MissionError, parse_mission
from mtvsim.io.validation import FileError, parse_model, read_mapping
from mtvsim.sim.campaign.columns import DEFAULT_METRICS, FIXED_COLUMNS, resolve_metrics
from mtvsim.sim.campaign.design import Campaign
from mtvsim.sim.campaign.paths import leaf_kind, parse_path, resolve_path

__all__ = [
    "CampaignError",
    "CampaignFile",
    "Choice",
    "Grid",
    "Normal",
    "PairedSeed",
    "Uniform",
    "load_campaign",
    "parse_campaign",
]

_NAME_RE = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_DISTRIBUTIONS = ("uniform", "normal", "choice", "grid", "paired_seed")
"""Tags of the parameters' union: pydantic's location parts, not the file's keys."""


class CampaignError(FileError):
    """A campaign file that cannot be used.

    Attributes
    ----------
    problems : list of str
        One line per problem, ``"<file>: <field path>: <what is wrong>; <how to fix>"``;
        ``str(error)`` is the first plus ``"(and N more)"``.
    """

    default_problem = "campaign: invalid"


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
    paired: ClassVar[bool] = False
    """Whether the value is one per replicate, shared by the grid's combinations
    (:class:`PairedSeed`)."""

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


class PairedSeed(_Parameter):
    """``distribution: paired_seed``: a whole-number seed (uint32) per *replicate*, i.e. per
    ``run // n_combinations``: every grid combination of a replicate gets the same value, so
    a grid of settings is compared on the same draws (paired), e.g. one
    ``true_depth_draw.seed`` per drawn bay under every ``planner.risk`` bound. The value is
    ``SeedSequence([seed, tag(name)], spawn_key=(replicate,))``'s first uint32: it depends on
    the campaign's seed, the parameter's name and the replicate only."""

    distribution: Literal["paired_seed"]

    paired: ClassVar[bool] = True

    def seed_for(self, campaign_seed: int, name: str, replicate: int) -> int:
        """The value of replicate ``replicate`` (see the class docstring)."""
        tag = int.from_bytes(hashlib.sha256(name.encode()).digest()[:4], "little")
        ss = np.random.SeedSequence([int(campaign_seed), tag], spawn_key=(int(replicate),))
        return int(ss.generate_state(1, np.uint32)[0])


Parameter = Annotated[
    Uniform | Normal | Choice | Grid | PairedSeed, Field(discriminator="distribution")
]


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


_BRACKET_HINT = ' (quote a path with [i] inside {...} or [...], e.g. "contacts[0].east_m")'


def _read_yaml(text: str, source: str, what: str) -> dict[str, Any]:
    """The file's top-level mapping (:func:`mtvsim.io.validation.read_mapping`); a YAML error
    at an unquoted ``[i]`` in a flow mapping says to quote the path."""
    try:
        return read_mapping(text, source, what, error=CampaignError)
    except CampaignError as exc:
        if "'['" not in exc.problems[0]:
            raise
        raise CampaignError([exc.problems[0] + _BRACKET_HINT, *exc.problems[1:]]) from None


@dataclass(frozen=True)
class _Base:
    """The base mission of a campaign: as text, as data, validated, and where it is read."""

    text: str
    data: dict[str, Any]
    mission: Mission
    folder: Path


def _base_mission(cf: CampaignFile, source: str, base_dir: Path) -> _Base:
    """The base mission, inline or a file relative to the campaign file, validated."""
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
        text = mpath.read_text(encoding="utf-8")
        base_source, folder = str(mpath), mpath.resolve().parent
    else:
        text = yaml.safe_dump(cf.mission, sort_keys=False)
        base_source, folder = f"{source}: mission", base_dir
    try:
        mission = parse_mission(text, source=base_source, base_dir=folder)
    except MissionError as exc:
        raise CampaignError(exc.problems) from None
    return _Base(text, _read_yaml(text, base_source, "base mission"), mission, folder)


_KIND_WORDS = {
    "integer": "a whole number",
    "literal": "one of a set of words",
    "bool": "true or false",
    "text": "text",
}


def _value_problem(p: Any, leaf: Any) -> str | None:
    """What is wrong with drawing ``p``'s values for a key of schema type ``leaf`` (None: ok)."""
    kind = leaf_kind(leaf)
    if p.paired and kind != "integer":
        what = _KIND_WORDS.get(kind, "not a whole number")
        return f": {p.path} takes {what}; distribution: paired_seed gives whole-number seeds"
    if p.random and isinstance(p, Uniform | Normal) and kind != "number":
        what = _KIND_WORDS.get(kind, "not a single number")
        return f": {p.path} takes {what}; use distribution: choice or grid for it"
    if kind == "literal" and isinstance(p, Choice | Grid):
        allowed = typing.get_args(leaf)
        bad = [v for v in p.values if v not in allowed]
        if bad:
            return (
                f".values: {bad[0]!r} is not allowed for {p.path}; use one of"
                f" {', '.join(map(str, allowed))}"
            )
    return None


def _parameter_path(name: str, p: Any, base: dict[str, Any], taken) -> tuple[str | int, ...]:
    """The checked mission path of parameter ``name``; ValueError (``"<where>: ..."`` after
    ``parameters.<name>``) when the parameter cannot be used."""
    if not _NAME_RE.match(name) or name in FIXED_COLUMNS:
        raise ValueError(
            ": the name must be a plain word (letters, digits, _) and not one of"
            f" {', '.join(FIXED_COLUMNS)}; rename it"
        )
    try:
        tokens = parse_path(p.path)
        leaf = resolve_path(tokens, base)
    except (InputError, ValueError) as exc:
        raise ValueError(f".path: {p.path!r}: {exc}") from None
    if tokens in (("seed",), ("mission",)):
        raise ValueError(
            f".path: {p.path} is set by the campaign itself (each run's seed and name);"
            " remove this parameter"
        )
    if tokens in taken:
        raise ValueError(f".path: {p.path} is varied by another parameter; keep one")
    problem = _value_problem(p, leaf)
    if problem:
        raise ValueError(problem)
    return tokens


def _parameter_paths(
    cf: CampaignFile, source: str, base: dict[str, Any]
) -> tuple[dict[str, tuple[str | int, ...]], list[str]]:
    """(name → mission path, problems) of the campaign's parameters."""
    paths: dict[str, tuple[str | int, ...]] = {}
    problems: list[str] = []
    for name, p in cf.parameters.items():
        try:
            paths[name] = _parameter_path(name, p, base, paths.values())
        except ValueError as exc:
            problems.append(f"{source}: parameters.{name}{exc}")
    return paths, problems


def _run_count(cf: CampaignFile, source: str) -> tuple[int, list[str]]:
    """(runs, problems): the file's ``runs`` (default the grid's combinations), checked to be
    a multiple of the combinations."""
    n_combos = math.prod(len(p.values) for p in cf.parameters.values() if not p.random)
    runs = cf.runs
    if runs is None:
        if all(p.random for p in cf.parameters.values()):
            return n_combos, [f"{source}: runs: required key is missing; add runs: <number>"]
        return n_combos, []
    if runs % n_combos:
        lo = max(n_combos, runs - runs % n_combos)
        return runs, [
            f"{source}: runs: {runs} is not a multiple of the {n_combos} grid combinations;"
            f" use {lo} or {lo + n_combos}"
        ]
    return runs, []


def _check_generated(campaign: Campaign) -> None:
    """Every generated mission must validate before anything runs."""
    run_problems: list[str] = []
    for i in range(campaign.runs):
        try:
            campaign.mission(campaign.spec(i))
        except MissionError as exc:
            run_problems.extend(exc.problems)
    if run_problems:
        raise CampaignError(run_problems)


def parse_campaign(
    text: str, source: str = "<string>", base_dir: str | Path | None = None
) -> Campaign:
    """Parse and validate campaign file text, and every mission it generates.

    Each run's mission is drawn and validated here, so that no run starts before every run
    is known to be a valid mission.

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
    cf = parse_model(
        CampaignFile, data, source, error=CampaignError, top="campaign", hidden=_DISTRIBUTIONS
    )
    if base_dir is None:
        base_dir = Path(source).parent if source != "<string>" else Path.cwd()
    base = _base_mission(cf, source, Path(base_dir).resolve())

    paths, problems = _parameter_paths(cf, source, base.data)
    metric_columns, metric_problems = resolve_metrics(cf.metrics, len(base.mission.legs))
    problems += [f"{source}: {p}" for p in metric_problems]
    clash = [m for m in metric_columns if m in cf.parameters]
    problems += [f"{source}: parameters.{m}: the name is also a metric; rename it" for m in clash]
    runs, run_problems = _run_count(cf, source)
    problems += run_problems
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
        base=base.data,
        base_dir=base.folder,
        base_text=base.text,
        _paths=paths,
    )
    _check_generated(campaign)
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
