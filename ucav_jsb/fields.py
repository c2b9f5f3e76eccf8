"""Typed, bounded fields and the strict model base that every settings model uses (scenario,
sweep, sensors, actuators, detector): one validation mechanism, pydantic v2.

Neutral ground: the detector's settings use these too, and the detector may import nothing of
the simulation or configuration side.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Any

from pydantic import (BaseModel, BeforeValidator, ConfigDict, GetCoreSchemaHandler,
                      GetJsonSchemaHandler)
from pydantic.json_schema import JsonSchemaValue
from pydantic_core import CoreSchema, PydanticCustomError, core_schema


def fmt_number(x: Any) -> str:
    """A number as a user wrote it: 3000 not 3000.0, 1.3 not 1.3000000000000003 where exact."""
    if isinstance(x, float) and x.is_integer() and abs(x) < 1e15:
        return str(int(x))
    if isinstance(x, float):
        return repr(x)
    return str(x)


_fmt = fmt_number


def _reject_bool(v: Any) -> Any:
    # pydantic's lax float accepts True/False; a YAML 'yes' where a number belongs is a mistake.
    if isinstance(v, bool):
        raise PydanticCustomError("number_type", "must be a number (got {got})", {"got": repr(v)})
    return v


@dataclass(frozen=True, slots=True)
class _Range:
    """Annotation for a bounded float: one readable message naming both bounds, and the bounds
    in the JSON Schema. (pydantic's ge/le report one side at a time, in its own words.)"""

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def _ok(self, x: float) -> bool:
        if self.lo is not None and (x <= self.lo if self.lo_open else x < self.lo):
            return False
        return not (self.hi is not None and (x >= self.hi if self.hi_open else x > self.hi))

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        if self.lo is not None and self.hi is not None and not (self.lo_open or self.hi_open):
            return f"between {_fmt(self.lo)} and {_fmt(self.hi)}{u}"
        parts = []
        if self.lo is not None:
            parts.append(f"{'>' if self.lo_open else '>='} {_fmt(self.lo)}{u}")
        if self.hi is not None:
            parts.append(f"{'<' if self.hi_open else '<='} {_fmt(self.hi)}{u}")
        return " and ".join(parts)

    def _check(self, x: float) -> float:
        if not self._ok(x):
            raise PydanticCustomError(
                "range", "must be {range} (got {got})", {"range": self.describe(), "got": _fmt(x)}
            )
        return x

    def __get_pydantic_core_schema__(
        self, source: Any, handler: GetCoreSchemaHandler
    ) -> CoreSchema:
        return core_schema.no_info_after_validator_function(self._check, handler(source))

    def __get_pydantic_json_schema__(
        self, schema: CoreSchema, handler: GetJsonSchemaHandler
    ) -> JsonSchemaValue:
        js = handler(schema)
        if self.lo is not None:
            js["exclusiveMinimum" if self.lo_open else "minimum"] = self.lo
        if self.hi is not None:
            js["exclusiveMaximum" if self.hi_open else "maximum"] = self.hi
        return js


Real = Annotated[float, BeforeValidator(_reject_bool)]
"""Any finite number (finiteness comes from ``allow_inf_nan=False`` on every model)."""
NonNegative = Annotated[float, BeforeValidator(_reject_bool), _Range(lo=0.0, unit="s")]
Positive = Annotated[float, BeforeValidator(_reject_bool), _Range(lo=0.0, lo_open=True, unit="s")]


class StrictModel(BaseModel):
    # Unknown keys are errors (with did-you-mean), inf/nan are not numbers, values are frozen.
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)

