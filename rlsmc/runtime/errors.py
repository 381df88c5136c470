"""One error type for bad input, reported as one line naming the key, the value and the rule."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping
from typing import Any


class ConfigError(ValueError):
    """Raised for invalid configuration; scripts print it as a single line and exit non-zero."""


def check_keys(node: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    unknown = sorted(set(node) - set(allowed))
    if unknown:
        raise ConfigError(
            f"{where}.{unknown[0]}: unknown key (allowed: {', '.join(sorted(allowed))})"
        )


def construct(cls: type, params: Mapping[str, Any], where: str) -> Any:
    """cls(**params) for a dataclass, with unknown/missing keys and bad values as ConfigError."""
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    check_keys(params, fields, where)
    missing = [
        n
        for n, f in fields.items()
        if n not in params
        and f.default is dataclasses.MISSING
        and f.default_factory is dataclasses.MISSING
    ]
    if missing:
        raise ConfigError(f"{where}.{missing[0]}: missing")
    for name, value in params.items():
        _check_number(value, f"{where}.{name}")
    try:
        obj = cls(**params)
    except (TypeError, ValueError) as err:
        raise ConfigError(f"{where}: {err}") from None
    return obj


def _check_number(value: Any, where: str) -> None:
    if isinstance(value, bool) or value is None:
        return
    if isinstance(value, str):
        raise ConfigError(f"{where}={value!r}: must be a number")
    if isinstance(value, list | tuple):
        for i, v in enumerate(value):
            _check_number(v, f"{where}[{i}]")
