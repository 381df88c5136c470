"""A config checked against its declarations (rlsmc/runtime/keys.py), one ConfigError per mistake.

Unknown keys (with a "did you mean"), missing keys, wrong types (a float such as 5.0 in an int
field, 'yes' in a bool field), non-finite numbers and broken rules are each one line naming the
key, the value and the rule. `check_config` checks a whole composed config once at start-up and
returns the defaults of keys no YAML set; `check_node` lets a builder check the node it is given
(only the keys present: tests and tools call builders with partial nodes).
"""

from __future__ import annotations

import dataclasses
import difflib
import functools
import types
import typing
from collections.abc import Mapping, Sequence
from typing import Any, Union

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from rlsmc.runtime.errors import ConfigError
from rlsmc.runtime.keys import MISSING, Options, Rule, finite


@dataclasses.dataclass(frozen=True)
class Kind:
    """A value's type: int, num, bool, str, any, list (of item), map (names to item), opt."""

    name: str
    item: Kind | None = None

    def text(self) -> str:
        if self.name in ("list", "map", "opt"):
            inner = self.item.text()
            return {"list": "a list, each ", "map": "a mapping of names to ", "opt": ""}[
                self.name
            ] + (inner + " or null" if self.name == "opt" else inner)
        return _TEXT[self.name]

    def ok(self, v: Any) -> bool:
        if self.name == "opt":
            return v is None or self.item.ok(v)
        if self.name == "list":
            return isinstance(v, list) and all(map(self.item.ok, v))
        if self.name == "map":
            return isinstance(v, dict) and all(map(self.item.ok, v.values()))
        return _OK[self.name](v)

    def base(self) -> Kind:
        return self.item.base() if self.item is not None else self


_TEXT = {
    "int": "an integer",
    "num": "a number",
    "bool": "true or false",
    "str": "a string",
    "any": "anything",
}
_OK = {
    "int": lambda v: isinstance(v, int) and not isinstance(v, bool),
    "num": lambda v: isinstance(v, int | float) and not isinstance(v, bool),
    "bool": lambda v: isinstance(v, bool),
    "str": lambda v: isinstance(v, str),
    "any": lambda v: True,
}


@dataclasses.dataclass(frozen=True)
class Entry:
    """One declared key: its type (kind) or node (a dataclass or Options), rules and default."""

    kind: Kind | None = None
    node: Any = None  # a declaration dataclass, or Options
    rules: tuple[Rule, ...] = ()
    required: bool = True
    fill: bool = False
    default: Any = None  # the value filled in when `fill`
    only: tuple[str, ...] | None = None


# -- declarations -> entries ---------------------------------------------------------------------
@functools.cache
def entries(decl: type) -> dict[str, Entry]:
    """The keys of a declaration dataclass (init fields; a Tensor in an annotation is ignored)."""
    hints = typing.get_type_hints(decl)
    out = {}
    for f in dataclasses.fields(decl):
        if not f.init:
            continue
        meta = f.metadata
        has_default = f.default is not MISSING or f.default_factory is not MISSING
        default = f.default if f.default is not MISSING else None
        if f.default_factory is not MISSING:
            default = f.default_factory()
        hint = hints[f.name]
        options = meta.get("options")
        node = options or (hint if dataclasses.is_dataclass(hint) else None)
        out[f.name] = Entry(
            kind=None if node is not None else _kind(hint),
            node=node,
            rules=tuple(meta.get("rules", ())),
            required=not has_default,
            fill=bool(meta.get("fill")),
            default=default,
            only=meta.get("only"),
        )
    return out


def _kind(hint: Any) -> Kind:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (Union, types.UnionType):
        rest = [a for a in args if a is not type(None) and getattr(a, "__name__", "") != "Tensor"]
        if len(rest) != 1:
            raise TypeError(f"{hint!r}: no config type for this annotation")
        kind = _kind(rest[0])
        return Kind("opt", kind) if type(None) in args else kind
    if origin in (list, tuple, Sequence) or hint in (list, tuple):
        return Kind("list", _kind(args[0]) if args else Kind("any"))
    if origin in (dict, Mapping) or hint is dict:
        return Kind("map", _kind(args[1]) if args else Kind("any"))
    known = {bool: "bool", int: "int", float: "num", str: "str", Any: "any"}
    if hint not in known:
        raise TypeError(f"{hint!r}: no config type for this annotation")
    return Kind(known[hint])


def node_entries(node: Any, value: dict, path: str) -> dict[str, Entry]:
    """The keys of a node: a dataclass's, or for Options the chosen `name`'s (checked here)."""
    if not isinstance(node, Options):
        return entries(node)
    name = value.get("name")
    if not (isinstance(name, str) and name in node.registry):
        raise ConfigError(
            f"{_join(path, 'name')}={_show(name)}: must be one of {', '.join(node.registry)}"
        )
    chosen = node.registry[name]
    if node.template is not None:
        out = dict(entries(node.template))
        for k in node.chosen:
            out[k] = dataclasses.replace(out[k], kind=None, node=chosen)
        return out
    own = entries(chosen)
    return own if "name" in own else {"name": Entry(kind=Kind("str")), **own}


# -- checking -------------------------------------------------------------------------------------
@dataclasses.dataclass
class _Pass:
    links: dict[str, str]  # interpolated path -> its ${…} text
    root: dict  # the whole config (a builder's check: its node at its place)
    literal_only: bool = False
    partial: bool = False
    fills: dict[str, Any] = dataclasses.field(default_factory=dict)


def check_config(cfg: DictConfig, decl: type, skip: tuple[str, ...] = ("hydra",)) -> dict:
    """Raise ConfigError for the first unknown, missing, unresolvable, mistyped, non-finite or
    rule-breaking key of the whole config; return {path: default} for the keys to fill in."""
    links: dict[str, str] = {}
    value = plain(cfg, "", links, skip)
    # Literal values first, so that a bad value is named where it is written (env.horizon), not
    # where an interpolation repeats it (eval.horizon: ${env.horizon}); then the rest.
    _node(value, decl, "", _Pass(links, value, literal_only=True))
    final = _Pass(links, value)
    _node(value, decl, "", final)
    return final.fills


def check_node(cfg: Any, decl: Any, where: str) -> None:
    """A builder's check of its own node: the keys present, against the same declarations."""
    if isinstance(cfg, DictConfig):
        value = plain(cfg, where, {})
    else:
        value = OmegaConf.to_container(OmegaConf.create(dict(cfg)), resolve=True)
    root: Any = value  # the node at its place, for rules that compare keys within it
    for part in reversed(where.split(".")):
        root = {part: root}
    _node(value, decl, where, _Pass({}, root, partial=True))


def _node(value: Any, node: Any, path: str, p: _Pass) -> None:
    if not isinstance(value, dict):
        keys = "" if isinstance(node, Options) else f" with keys {', '.join(entries(node))}"
        raise ConfigError(f"{path}={_show(value)}: must be a config node{keys}")
    spec = node_entries(node, value, path)
    for k in value:
        if k not in spec:
            raise ConfigError(f"{_join(path, k)}={_show(value[k])}: {_unknown(k, spec, path)}")
    for k, entry in spec.items():
        sub = _join(path, k)
        if k not in value:
            if entry.fill:
                p.fills[sub] = entry.default
            elif entry.required and not p.partial:
                raise ConfigError(
                    f"{sub}: missing (every key of {path or 'the config'} must be set in its YAML)"
                )
            continue
        if entry.node is not None:
            _node(value[k], entry.node, sub, p)
        else:
            _leaf(value[k], entry, sub, p)


def _leaf(v: Any, entry: Entry, path: str, p: _Pass) -> None:
    linked = [q for q in p.links if q == path or q.startswith((f"{path}.", f"{path}["))]
    if p.literal_only and linked:
        return
    head = f"{path}={_show(v)}" + (f" (from {p.links[path]})" if path in p.links else "")
    choice = next((r for r in entry.rules if r.choice), None)
    if not entry.kind.ok(v):
        if choice is not None:
            text = ("a list, each " if choice.each else "") + choice.text
        else:
            text = entry.kind.text()
        raise ConfigError(f"{head}: must be {text}")
    if not finite(v):
        scalar = isinstance(v, float)
        raise ConfigError(f"{head}: {'must be' if scalar else 'every number must be'} finite")
    if v is None:
        return
    integer = "an integer " if entry.kind.base().name == "int" else ""
    for rule in entry.rules:
        if rule.other is not None:
            other = _at(p.root, rule.other)
            if not _OK["num"](other) or rule.ok(v, other):  # a bad `other` is named at its key
                continue
            raise ConfigError(f"{head}: must be {rule.text.format(other=other)}")
        prefix = "" if rule.choice else integer
        if rule.each:
            if not all(rule.ok(x) for x in v):
                raise ConfigError(f"{head}: each must be {prefix}{rule.text}")
        elif not rule.ok(v):
            raise ConfigError(f"{head}: must be {prefix}{rule.text}")


def _at(root: dict, path: str) -> Any:
    node: Any = root
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node


def readers(decl: type, path: Sequence[str]) -> tuple[str, ...] | None:
    """The entry points declared to read the key at `path` (None: all of them)."""
    node: Any = decl
    for part in path:
        if node is None or isinstance(node, Options):
            return None
        entry = entries(node).get(part)
        if entry is None:
            return None
        if entry.only is not None:
            return entry.only
        node = entry.node
    return None


# -- the config as plain values -------------------------------------------------------------------
def plain(node: Any, path: str, links: dict[str, str], skip: tuple[str, ...] = ()) -> Any:
    """The resolved config as dicts and lists; records interpolations in `links` by path."""
    if isinstance(node, DictConfig):
        keys = [k for k in node.keys() if not (path == "" and k in skip)]
        return {k: _child(node, k, _join(path, k), links) for k in keys}
    if isinstance(node, ListConfig):
        return [_child(node, i, f"{path}[{i}]", links) for i in range(len(node))]
    return node


def _child(node: DictConfig | ListConfig, key: Any, path: str, links: dict[str, str]) -> Any:
    if OmegaConf.is_interpolation(node, key):
        links[path] = str(OmegaConf.to_container(node, resolve=False)[key])
    try:
        value = node[key]
    except OmegaConfBaseException as err:
        reason = str(err).splitlines()[0] if str(err) else type(err).__name__
        raise ConfigError(f"{path}: cannot be read ({reason})") from None
    return plain(value, path, links)


def _unknown(key: str, spec: Mapping[str, Any], path: str) -> str:
    close = difflib.get_close_matches(str(key), list(spec), n=1)
    hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(spec)}"
    return f"unknown key in {path or 'the config'} ({hint})"


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _show(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
