"""The wall between the world's truth and the vehicle's autonomy (issue 13 item 1).

Onboard code (the pilot, its :class:`~mtvsim.sim.onboard.Onboard`, perception) is built and
called without the truth: it imports no truth module, no parameter or field of it is typed as
truth, and after a run nothing reachable from the pilot is a truth object. The walker that
proves the last is checked first on an object that does hold the truth.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import types
import typing
from pathlib import Path

import numpy as np
import pytest
import yaml

import mtvsim
from mtvsim.io.log import LogWriter
from mtvsim.io.mission import parse_mission
from mtvsim.sensing.sonar import SonarTruth
from mtvsim.sim import onboard, perception, pilot
from mtvsim.sim.runner import _Loop
from mtvsim.sim.setup import build_run
from mtvsim.sim.world import World
from mtvsim.world.contacts import Contact, ContactSet

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = Path(mtvsim.__file__).parent
ONBOARD_MODULES = (onboard, perception, pilot)
TRUTH_TYPES = (World, ContactSet, Contact, SonarTruth)
TRUTH_MODULES = (
    "mtvsim.sim.world",
    "mtvsim.world.contacts",
    "mtvsim.sim.runner",
    "mtvsim.sim.setup",
    "mtvsim.sim.recorder",
)
"""What onboard code may not import: the truth, and the modules that hold it for the run."""


def _imports(module) -> set[str]:
    """Every module a source file imports (at the top or inside a function)."""
    tree = ast.parse(Path(module.__file__).read_text())
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            found.add(node.module)
            found.update(f"{node.module}.{a.name}" for a in node.names)
    return found


@pytest.mark.parametrize("module", ONBOARD_MODULES, ids=lambda m: m.__name__)
def test_onboard_modules_import_no_truth(module):
    bad = sorted(i for i in _imports(module) if i.startswith(TRUTH_MODULES))
    assert bad == [], f"{module.__name__} imports the truth: {bad}"


def _truth_in_hint(hint) -> bool:
    if isinstance(hint, type) and issubclass(hint, TRUTH_TYPES):
        return True
    return any(_truth_in_hint(a) for a in typing.get_args(hint))


def _callables():
    """Every function, method and dataclass of the onboard modules, with its name."""
    for module in ONBOARD_MODULES:
        for name, obj in vars(module).items():
            if getattr(obj, "__module__", None) != module.__name__:
                continue
            if inspect.isfunction(obj):
                yield f"{module.__name__}.{name}", obj
            elif inspect.isclass(obj):
                for attr, member in vars(obj).items():
                    if inspect.isfunction(member):
                        yield f"{module.__name__}.{name}.{attr}", member


def test_no_onboard_parameter_or_field_is_typed_as_truth():
    checked = 0
    for name, fn in _callables():
        hints = typing.get_type_hints(fn)
        bad = [k for k, h in hints.items() if _truth_in_hint(h)]
        assert bad == [], f"{name} takes the truth: {bad}"
        checked += 1
    assert checked > 20  # the pilot's methods were looked at
    for field in dataclasses.fields(onboard.Onboard):
        hint = typing.get_type_hints(onboard.Onboard)[field.name]
        assert not _truth_in_hint(hint), f"Onboard.{field.name} is the truth"


def _reachable(root, stop=()) -> list[object]:
    """Every object reachable from ``root`` through instance attributes, containers and bound
    methods (not through modules, classes or functions, whose globals reach everything)."""
    seen: set[int] = set()
    out = []
    todo = [root]
    while todo:
        obj = todo.pop()
        if id(obj) in seen or isinstance(
            obj, (types.ModuleType, type, types.FunctionType, types.BuiltinFunctionType)
        ):
            continue
        seen.add(id(obj))
        out.append(obj)
        if isinstance(obj, np.ndarray):
            if obj.base is not None:
                todo.append(obj.base)
            continue
        if isinstance(obj, dict):
            todo.extend(obj.keys())
            todo.extend(obj.values())
        elif isinstance(obj, (list, tuple, set, frozenset)):
            todo.extend(obj)
        elif isinstance(obj, types.MethodType):
            todo.append(obj.__self__)
        elif isinstance(obj, types.CellType):
            todo.append(obj.cell_contents)
        if hasattr(obj, "__dict__") and not isinstance(obj, (str, bytes, np.ndarray)):
            todo.append(vars(obj))
        for slot in getattr(type(obj), "__slots__", ()):
            if isinstance(slot, str) and hasattr(obj, slot):
                todo.append(getattr(obj, slot))
        for cls in type(obj).__mro__:
            if dataclasses.is_dataclass(cls) and not hasattr(obj, "__dict__"):
                todo.extend(getattr(obj, f.name) for f in dataclasses.fields(cls))
    return out


def _truth_found(objs, world: World, x_true: np.ndarray) -> list[str]:
    arrays = {id(world.depth_m), id(world.sonar_truth.depth_m), id(x_true)}
    return [type(o).__name__ for o in objs if isinstance(o, TRUTH_TYPES) or id(o) in arrays]


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """A short run of the TMA crossing (a contact, passive and active sonar, the TMA
    policy) with the EKF and uncharted shoals: the loop after 300 s."""
    path = ROOT / "missions" / "tma_crossing.yaml"
    data = yaml.safe_load(path.read_text())
    data["time_limit_s"] = 300
    data["navigation"] = {"estimator": "ekf"}
    data["uncharted_shoals"] = [{"east_m": 2500, "north_m": 2500, "radius_m": 60, "depth_m": 2}]
    mission = parse_mission(yaml.safe_dump(data), source=str(path), base_dir=path.parent)
    log_path = tmp_path_factory.mktemp("wall") / "wall.h5"
    with LogWriter(log_path, kind="mission", mission_text=mission.text, seed=1) as log:
        loop = _Loop(build_run(mission, 1), log, None)
        summary = loop.fly()
    return loop, summary


@pytest.mark.slow
def test_the_walker_finds_the_truth_where_it_is(flown):
    loop, _ = flown
    holder = types.SimpleNamespace(inner=[{"w": types.SimpleNamespace(world=loop.world)}])
    assert "World" in _truth_found(_reachable(holder), loop.world, loop.x)
    assert "ContactSet" in _truth_found(_reachable(loop.world), loop.world, loop.x)
    # The loop holds the truth (and the pilot): the walk from it finds both.
    found = _reachable(loop)
    assert id(loop.pilot) in {id(o) for o in found}
    assert "World" in _truth_found(found, loop.world, loop.x)


@pytest.mark.slow
def test_nothing_reachable_from_the_pilot_is_the_truth(flown):
    loop, summary = flown
    assert summary.sim_time_s >= 290.0  # it flew: plans, scans, MPC steps and estimates
    assert loop.pilot.journal.n_plans >= 1 and loop.onboard.tma is not None
    found = _reachable(loop.pilot)
    ids = {id(o) for o in found}
    assert {id(loop.onboard.belief), id(loop.onboard.mpc), id(loop.onboard.tma)} <= ids
    assert _truth_found(found, loop.world, loop.x) == []
