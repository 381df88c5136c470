"""How a config key is declared: once, as a field of its node's dataclass, next to the builder
that reads it (rlsmc/sim/config.py, rlsmc/agent/config.py, …).

The field's annotation is the key's type (int, float, bool, str, list[float], float | None,
dict[str, list[float]], another node's dataclass); `key(...)` adds its rules, a default and the
entry points that read it:

    @node
    class Env:
        ts: float = key(gt(0))                  # sample time [s]
        horizon: int = key(ge(1))
        q: list[float] = key(each(ge(0)))
        bound_on: str = key(one_of(BOUND_ON))
        jitter: float = key(ge(0), default=0.0)  # a new key: this line is the only edit

A field without a default takes its value from the group's YAML (each value lives there once);
one with `default=` may be left out of every YAML. rlsmc/runtime/validate.py checks a config
against these declarations; the YAML files hold the values.
"""

from __future__ import annotations

import dataclasses
import math
import typing
from collections.abc import Callable, Iterable, Mapping
from typing import Any

MISSING = dataclasses.MISSING


@dataclasses.dataclass(frozen=True)
class Rule:
    """A value rule; `text` completes "must be …" ("> 0", "in (0, 1]", "one of rk4, euler").

    `each`: the rule holds for every item of a list. `other`: the rule compares the value with the
    key at that dotted path (ok(value, other)); its text may name it as {other}."""

    text: str
    ok: Callable[..., bool]
    each: bool = False
    other: str | None = None
    choice: bool = False  # one_of: a value of the wrong type is told the choices


@dataclasses.dataclass(frozen=True)
class Options:
    """A config group whose node's keys depend on its `name` (one registry per group).

    registry: name -> the chosen class. Its node is that class's fields when it declares `name`
    itself (rlsmc/agent/config.py), else `name` plus its fields (a reference), or, with a
    `template`, the template's keys whose fields listed in `chosen` are each the chosen class's
    node (plant: name, truth, model, mismatch)."""

    registry: Mapping[str, type]
    template: type | None = None
    chosen: tuple[str, ...] = ()


def key(
    *rules: Rule,
    default: Any = MISSING,
    only: str | Iterable[str] | None = None,
    options: Options | None = None,
) -> Any:
    """A declared config key (a dataclass field).

    default: the value when no YAML sets the key (written into the composed config).
    only: the entry points ("train", "evaluate") that read the key; a command-line override of
    it for another entry point is warned about (rlsmc: warning: …) and the run goes on.
    options: the node's keys depend on its `name` (see Options)."""
    if isinstance(only, str):
        only = (only,)
    metadata = {
        "rules": rules,
        "only": tuple(only) if only is not None else None,
        "options": options,
        "fill": default is not MISSING,
    }
    if default is not MISSING and isinstance(default, list | dict):
        value = default
        return dataclasses.field(default_factory=lambda: value.copy(), metadata=metadata)
    return dataclasses.field(default=default, metadata=metadata)


@typing.dataclass_transform(kw_only_default=True, field_specifiers=(key, dataclasses.field))
def node(cls: type) -> type:
    """A config node's declaration: a keyword-only dataclass whose fields are its keys."""
    return dataclasses.dataclass(kw_only=True)(cls)


def _num(v: float) -> str:
    return f"{v:g}"


def gt(bound: float) -> Rule:
    return Rule(f"> {_num(bound)}", lambda v: v > bound)


def ge(bound: float) -> Rule:
    return Rule(f">= {_num(bound)}", lambda v: v >= bound)


def le(bound: float) -> Rule:
    return Rule(f"<= {_num(bound)}", lambda v: v <= bound)


def lt(bound: float) -> Rule:
    return Rule(f"< {_num(bound)}", lambda v: v < bound)


def within(low: float, high: float) -> Rule:
    """low < v <= high."""
    return Rule(f"in ({_num(low)}, {_num(high)}]", lambda v: low < v <= high)


def one_of(names: Iterable[str]) -> Rule:
    names = tuple(names)
    return Rule(f"one of {', '.join(names)}", lambda v: v in names, choice=True)


def each(rule: Rule) -> Rule:
    return dataclasses.replace(rule, each=True)


def ge_key(path: str) -> Rule:
    """v >= the value at `path` (e.g. trainer.warmup_steps >= buffer.batch_size)."""
    return Rule(f">= {path} ({{other}})", lambda v, other: v >= other, other=path)


def nonempty() -> Rule:
    return Rule("a non-empty list", lambda v: len(v) > 0)


def pair() -> Rule:
    """[low, high] with low < high."""
    return Rule("[low, high] with low < high", lambda v: len(v) == 2 and v[0] < v[1])


def finite(v: Any) -> bool:
    """Every number in v (a number, or nested lists and mappings of them) is finite."""
    if isinstance(v, float):
        return math.isfinite(v)
    if isinstance(v, list | tuple):
        return all(map(finite, v))
    if isinstance(v, dict):
        return all(map(finite, v.values()))
    return True
