"""The sweep file: a base scenario, a grid of dotted keys, Monte Carlo repeats; every case
built and validated before anything runs.

The cases are the cartesian product of the grid (in file order) repeated `monte_carlo.runs`
times. Every case gets a seed from the root seed and its index (numpy SeedSequence), so
results do not depend on the worker count, the executor or the completion order; and a
deterministic id, a hash of its resolved scenario (seed included). Grid keys named in
`monte_carlo.paired` do not count in that index: cases that differ only in them share their
draws and seed, so they fly the same uncertain plant and the same noise.
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

import numpy as np
from pydantic import (AfterValidator, ConfigDict, Discriminator, Field, Tag, ValidationError,
                      WithJsonSchema, model_validator)
from pydantic.json_schema import SkipJsonSchema
from pydantic_core import PydanticCustomError

from ucav_jsb.fields import Block, Integer, Real, Seed, StrictModel, _Range

from ucav_jsb.jsonsafe import jsonable

from .dotted import set_dotted
from .problems import FILE_PATH, Problem, ScenarioError, problems_from_validation_error
from .scenario import scenario_from_dict, scenario_json_schema
from .yamlfile import read_yaml as _read_yaml



_DOTTED_KEY = r"^[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])*(\.[A-Za-z_][A-Za-z0-9_]*(\[[0-9]+\])*)*$"


class Normal(StrictModel):
    """A normal draw: ``{normal: [mean, std]}``."""

    normal: tuple[Real, Annotated[Real, _Range(lo=0.0)]] = Field(
        description="[mean, standard deviation], in the key's unit")


class Uniform(StrictModel):
    """A uniform draw: ``{uniform: [low, high]}``."""

    uniform: tuple[Real, Real] = Field(description="[low, high], in the key's unit")

    @model_validator(mode="after")
    def _ordered(self) -> Uniform:
        lo, hi = self.uniform
        if lo > hi:
            raise PydanticCustomError("uniform_order", "low must not exceed high (got [{lo}, "
                                      "{hi}])", {"lo": lo, "hi": hi})
        return self


class Choice(StrictModel):
    """An equally likely pick: ``{choice: [a, b, ...]}``."""

    choice: Annotated[list[Any], Field(min_length=1)] = Field(
        description="The values to pick from, each equally likely")


def _distribution_kind(v: Any) -> str:
    if isinstance(v, Mapping) and len(v) == 1:
        key = next(iter(v))
        if key in ("normal", "uniform", "choice"):
            return str(key)
    return "invalid"


def _reject_distribution(v: Any) -> Any:
    raise PydanticCustomError(
        "distribution", "must be one of {normal: [mean, std]}, {uniform: [low, high]}, "
        "{choice: [...]} (got {got})", {"got": repr(v)})


Distribution = Annotated[
    Annotated[Normal, Tag("normal")] | Annotated[Uniform, Tag("uniform")]
    | Annotated[Choice, Tag("choice")]
    | Annotated[SkipJsonSchema[Annotated[Any, AfterValidator(_reject_distribution)]],
                Tag("invalid")],
    Discriminator(_distribution_kind)]
"""How one key is drawn, afresh for every case from the case's own random stream."""

# SeedSequence spawn tag of the draws, apart from the case seeds (spawn_key (index,)).
_DRAW_TAG = 0x4D43


class MonteCarlo(StrictModel):
    """Repeats of every grid point, each with its own seed drawn from ``seed``, and keys drawn
    from distributions."""

    runs: Annotated[Integer, _Range(1, 100000)] = Field(
        1, description="Repeats of every grid point [-]."
    )
    seed: Seed = Field(0, description="Root seed the case seeds are drawn from [-].")
    vary: Annotated[dict[str, Distribution], WithJsonSchema({
        "type": "object",
        "description": "Dotted scenario keys (e.g. plant.hinge_scale.elevator_left) drawn "
        "for every case: {normal: [mean, std]}, {uniform: [low, high]} or {choice: [...]}.",
        "patternProperties": {_DOTTED_KEY: {"description": "The key's distribution.",
                                            "anyOf": [m.model_json_schema()
                                                      for m in (Normal, Uniform, Choice)]}},
        "additionalProperties": False})] = Field(default_factory=dict)
    paired: list[str] = Field(
        default_factory=list, description="Grid keys whose values fly the same flight: cases "
        "that differ only in these keys get the same draws and the same seed (common random "
        "numbers), so a comparison across their values (e.g. the control modes) is paired, "
        "flight for flight. Default: none, every case its own draws.")


def draw(dist: Normal | Uniform | Choice, rng: np.random.Generator) -> Any:
    """One value of a distribution (plain Python types, JSON-safe)."""
    if isinstance(dist, Normal):
        return float(rng.normal(*dist.normal))
    if isinstance(dist, Uniform):
        return float(rng.uniform(*dist.uniform))
    return copy.deepcopy(dist.choice[int(rng.integers(len(dist.choice)))])


def case_draws(root_seed: int, index: int, vary: Mapping[str, Any]) -> dict[str, Any]:
    """The drawn values of case ``index``: one draw per key in file order, from the case's
    own stream, so they depend on neither the executor nor the worker count."""
    rng = np.random.default_rng(np.random.SeedSequence(root_seed,
                                                       spawn_key=(index, _DRAW_TAG)))
    return {k: draw(d, rng) for k, d in vary.items()}


# The base scenario is validated per case (after the grid values are set), not here; the
# schema still shows its keys: sweep_json_schema points this branch at the scenario schema.
_INLINE_BASE = {"type": "object", "title": "inline scenario"}
_InlineBase = Annotated[dict[str, Any], WithJsonSchema(_INLINE_BASE)]
_Grid = Annotated[
    dict[str, Annotated[list[Any], Field(min_length=1)]],
    WithJsonSchema({
        "type": "object",
        "description": "Dotted scenario keys (e.g. damage[0].failure_rate), each with the "
        "non-empty list of values it takes; the cases are their cartesian product.",
        "patternProperties": {_DOTTED_KEY: {
            "type": "array", "minItems": 1, "description": "The values this key takes.",
            "items": {"description": "A value of that scenario key (its type and unit)."},
        }},
        "additionalProperties": False,
    }),
]


class SweepFile(StrictModel):
    """A sweep file: a base scenario, a grid of dotted keys, Monte Carlo repeats."""

    model_config = ConfigDict(title="ucav-jsb sweep")

    base: str | _InlineBase = Field(
        description="A scenario file (relative to this file) or an inline scenario mapping."
    )
    grid: _Grid = Field(default_factory=dict)
    monte_carlo: Annotated[MonteCarlo, Block] = Field(
        default_factory=MonteCarlo,  # type: ignore[arg-type]
        description="Repeats and the root seed.",
    )
    name: str | None = Field(
        None, description="Names the cases (NAME-00000, ...). Default: the file's stem.",
        min_length=1,
    )


def _usable_part(data: Mapping[str, Any], err: ValidationError) -> SweepFile | None:
    """The sweep file with every top-level key (or grid entry) that failed left out, so the
    cases can still be built and checked; None if nothing usable is left (no base)."""
    if not isinstance(data, Mapping):
        return None
    kept: dict[str, Any] = dict(data)
    grid = dict(kept["grid"]) if isinstance(kept.get("grid"), Mapping) else None
    mc = dict(kept["monte_carlo"]) if isinstance(kept.get("monte_carlo"), Mapping) else None
    vary = dict(mc["vary"]) if mc is not None and isinstance(mc.get("vary"), Mapping) else None
    for e in err.errors():
        loc = e["loc"]
        if not loc:
            return None
        if loc[0] == "grid" and grid is not None and len(loc) > 1:
            grid.pop(loc[1], None)
        elif loc[:2] == ("monte_carlo", "vary") and vary is not None and len(loc) > 2:
            vary.pop(loc[2], None)
        else:
            kept.pop(loc[0], None)
    if grid is not None and "grid" in kept:
        kept["grid"] = grid
    if vary is not None and "monte_carlo" in kept:
        kept["monte_carlo"] = {**mc, "vary": vary}
    try:
        return SweepFile.model_validate(kept)
    except ValidationError:
        return None


def sweep_json_schema() -> dict[str, Any]:
    """JSON Schema of the sweep file; its inline base is the scenario schema."""
    schema = SweepFile.model_json_schema()
    base = schema["properties"]["base"]
    base["anyOf"] = [{"$ref": "#/$defs/Scenario"} if b == _INLINE_BASE else b
                     for b in base["anyOf"]]
    scenario = scenario_json_schema()
    scenario.pop("$schema")
    defs = {**scenario.pop("$defs", {}), **schema.get("$defs", {}), "Scenario": scenario}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", **schema, "$defs": defs}


class SweepError(ScenarioError):
    """A sweep that cannot be used; ``problems`` lists every problem found (its cases'
    included), as ScenarioError does."""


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
    varied_keys: list[str] = field(default_factory=list)  # drawn by monte_carlo.vary

    @property
    def value_keys(self) -> list[str]:
        """Every key a case sets: the grid's, then the drawn ones (summary.csv columns)."""
        return [*self.grid_keys, *self.varied_keys]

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
    problems = list(problems or [])
    try:
        spec: SweepFile | None = SweepFile.model_validate(data)
    except ValidationError as exc:
        problems += problems_from_validation_error(exc, SweepFile)
        spec = _usable_part(data, exc)
    base_dir = Path(base_dir)
    base_dict: dict[str, Any] | None = None
    scen_dir = base_dir
    base = spec.base if spec is not None else None
    if isinstance(base, str):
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
    elif base is not None:
        base_dict = copy.deepcopy(dict(base))

    grid = spec.grid if spec is not None else {}
    keys = [str(k) for k in grid]
    axes = [list(v) for v in grid.values()]
    mc = spec.monte_carlo if spec is not None else MonteCarlo()
    runs, root_seed = mc.runs, mc.seed
    for i, k in enumerate(mc.paired):
        if k not in grid:
            problems.append(Problem(f"monte_carlo.paired[{i}]", f"{k!r} is not a grid key: "
                                    "only a swept key can be paired"))
    unpaired = [i for i, k in enumerate(keys) if k not in mc.paired]
    unpaired_sizes = [len(axes[i]) for i in unpaired]
    for k in mc.vary:
        if k in grid:
            problems.append(Problem(f"monte_carlo.vary.{k}", "is also a grid key: a key is "
                                    "either swept or drawn"))

    name = (spec.name if spec is not None else None) or name_default
    cases: list[Case] = []
    # Cases are built (and validated) even when the sweep file has other problems, so one
    # pass reports everything; bad top-level values fall back to their defaults for this.
    if base_dict is not None:
        seen: dict[tuple[str, str], int] = {}
        index = 0
        for at in itertools.product(*(range(len(a)) for a in axes)):
            combo = tuple(axes[i][j] for i, j in enumerate(at))
            # the case's place among the unpaired grid points: its draws and seed
            point = int(np.ravel_multi_index([at[i] for i in unpaired], unpaired_sizes)
                        ) if unpaired else 0
            for run in range(runs):
                d = copy.deepcopy(base_dict)
                values = dict(zip(keys, combo))
                stream = point * runs + run
                drawn = case_draws(root_seed, stream, mc.vary)
                case_problems: list[Problem] = []
                for where, vals in (("grid", values), ("monte_carlo.vary", drawn)):
                    for k, v in vals.items():
                        try:
                            set_dotted(d, k, copy.deepcopy(v))
                        except ScenarioError as exc:
                            case_problems += [Problem(f"{where}.{p.path}", p.message)
                                              for p in exc.problems]
                values.update(drawn)
                seed = case_seed(root_seed, stream)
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
                    cases.append(Case(index, case_id(resolved), jsonable(values), run, seed,
                                      resolved, str(scen_dir)))
                index += 1
    if problems:
        raise SweepError(problems, source)
    return Sweep(name, source, cases, keys, root_seed, runs, list(mc.vary))


def _short(v: Any) -> str:
    t = json.dumps(v, sort_keys=True) if not isinstance(v, str) else v
    return t if len(t) <= 40 else t[:37] + "..."




