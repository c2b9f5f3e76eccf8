"""The sweep file: a base scenario, a grid of dotted keys, Monte Carlo repeats; every case
built and validated before anything runs.

The cases are the cartesian product of the grid (in file order) repeated `monte_carlo.runs`
times. Every case gets a seed from the root seed and its index (numpy SeedSequence), so
results do not depend on the worker count, the executor or the completion order; and a
deterministic id, a hash of its resolved scenario (seed included).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .dotted import set_dotted
from .problems import FILE_PATH, Problem, ScenarioError
from .scenario import scenario_from_dict
from .yamlfile import read_yaml as _read_yaml

SWEEP_KEYS = ("base", "grid", "monte_carlo", "name")


class SweepError(Exception):
    def __init__(self, problems: list[Problem], source: Path | None = None):
        self.problems = problems
        self.source = source
        super().__init__("\n".join(str(p) for p in problems))


@dataclass(frozen=True)
class Case:
    index: int
    case_id: str
    values: dict[str, Any]  # the swept values, dotted key -> value
    run: int  # monte-carlo repeat number
    seed: int
    scenario: dict[str, Any]  # resolved scenario dict (JSON types)
    base_dir: str

    def to_json(self) -> dict[str, Any]:
        return {"index": self.index, "case_id": self.case_id, "values": self.values,
                "run": self.run, "seed": self.seed, "scenario": self.scenario,
                "base_dir": self.base_dir}


@dataclass
class Sweep:
    """A validated sweep: every case already built and checked."""

    name: str
    source: Path | None
    case_list: list[Case]
    grid_keys: list[str]
    root_seed: int
    runs: int

    def cases(self) -> list[Case]:
        """The cases in index order (a copy of the list; the cases themselves are frozen)."""
        return list(self.case_list)


def case_seed(root_seed: int, index: int) -> int:
    """The case's own seed: independent streams per index from the root (SeedSequence)."""
    ss = np.random.SeedSequence(root_seed, spawn_key=(index,))
    return int(ss.generate_state(1, dtype=np.uint32)[0])


def case_id(scenario: Mapping[str, Any]) -> str:
    text = json.dumps(scenario, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def load_sweep(path: Path) -> Sweep:
    """Read a sweep file, build and validate every case; SweepError lists every problem."""
    path = Path(path)
    try:
        data, problems = _read_yaml(path)
    except ScenarioError as exc:
        raise SweepError(exc.problems, path) from None
    return sweep_from_dict(data, path.resolve().parent, path.stem, path, problems)


def sweep_from_dict(data: Mapping[str, Any], base_dir: Path, name_default: str = "sweep",
                    source: Path | None = None, problems: list[Problem] | None = None
                    ) -> Sweep:
    import difflib

    problems = list(problems or [])
    for k in data:
        if k not in SWEEP_KEYS:
            hint = difflib.get_close_matches(str(k), SWEEP_KEYS, n=1)
            problems.append(Problem(str(k), "unknown key" + (f"; did you mean '{hint[0]}'?"
                                                             if hint else "")))
    base_dir = Path(base_dir)
    base = data.get("base")
    base_dict: dict[str, Any] | None = None
    scen_dir = base_dir
    if base is None:
        problems.append(Problem("base", "required: a scenario file (relative to this file) "
                                "or an inline scenario mapping"))
    elif isinstance(base, str):
        bp = (base_dir / base) if not Path(base).is_absolute() else Path(base)
        try:
            base_dict, extra = _read_yaml(bp)
            problems += [Problem(f"base({base}).{p.path}" if p.path != FILE_PATH else "base",
                                 p.message) for p in extra]
            scen_dir = bp.resolve().parent
            base_dict = dict(base_dict)
            base_dict.setdefault("name", bp.stem)
        except ScenarioError as exc:
            problems += [Problem("base", f"{base}: {p.message}") for p in exc.problems]
    elif isinstance(base, Mapping):
        base_dict = copy.deepcopy(dict(base))
    else:
        problems.append(Problem("base", "must be a scenario file path or a mapping"))

    grid = data.get("grid", {}) or {}
    keys: list[str] = []
    axes: list[list[Any]] = []
    if not isinstance(grid, Mapping):
        problems.append(Problem("grid", "must be a mapping of dotted keys to lists of values"))
        grid = {}
    for k, vals in grid.items():
        if not isinstance(vals, list) or not vals:
            problems.append(Problem(f"grid.{k}", "must be a non-empty list of values"))
            continue
        keys.append(str(k))
        axes.append(vals)

    mc = data.get("monte_carlo", {}) or {}
    runs, root_seed = 1, 0
    if not isinstance(mc, Mapping):
        problems.append(Problem("monte_carlo", "must be a mapping {runs, seed}"))
        mc = {}
    for k in mc:
        if k not in ("runs", "seed"):
            problems.append(Problem(f"monte_carlo.{k}", "unknown key (expected runs, seed)"))
    r = mc.get("runs", 1)
    if not isinstance(r, int) or isinstance(r, bool) or not 1 <= r <= 100000:
        problems.append(Problem("monte_carlo.runs", f"must be an integer >= 1 (got {r!r})"))
    else:
        runs = r
    s = mc.get("seed", 0)
    if not isinstance(s, int) or isinstance(s, bool) or s < 0:
        problems.append(Problem("monte_carlo.seed", f"must be an integer >= 0 (got {s!r})"))
    else:
        root_seed = s

    name = str(data.get("name") or name_default)
    cases: list[Case] = []
    # Cases are built (and validated) even when the sweep file has other problems, so one
    # pass reports everything; bad top-level values fall back to one run for this.
    if base_dict is not None:
        seen: dict[tuple[str, str], int] = {}
        index = 0
        for combo in itertools.product(*axes) if axes else [()]:
            for run in range(runs):
                d = copy.deepcopy(base_dict)
                values = dict(zip(keys, combo))
                case_problems: list[Problem] = []
                for k, v in values.items():
                    try:
                        set_dotted(d, k, copy.deepcopy(v))
                    except ScenarioError as exc:
                        case_problems += [Problem(f"grid.{p.path}", p.message)
                                          for p in exc.problems]
                seed = case_seed(root_seed, index)
                d.setdefault("sensors", {})
                if isinstance(d["sensors"], dict):
                    d["sensors"] = {**d["sensors"], "seed": seed}
                d["name"] = f"{name}-{index:05d}"
                resolved: dict[str, Any] | None = None
                if not case_problems:
                    try:
                        sc = scenario_from_dict(d, base_dir=scen_dir)
                        resolved = sc.to_dict()
                    except ScenarioError as exc:
                        case_problems = exc.problems
                for p in case_problems:
                    key = (p.path, p.message)
                    if key not in seen:
                        seen[key] = index
                        where = ", ".join(f"{k}={_short(v)}" for k, v in values.items())
                        problems.append(Problem(p.path, f"{p.message} (case {index}"
                                                f"{': ' + where if where else ''})"))
                if resolved is not None:
                    cases.append(Case(index, case_id(resolved), _jsonable(values), run, seed,
                                      resolved, str(scen_dir)))
                index += 1
    if problems:
        raise SweepError(problems, source)
    return Sweep(name, source, cases, keys, root_seed, runs)


def _short(v: Any) -> str:
    t = json.dumps(v, sort_keys=True) if not isinstance(v, str) else v
    return t if len(t) <= 40 else t[:37] + "..."


def _jsonable(x: Any) -> Any:
    return json.loads(json.dumps(x))


