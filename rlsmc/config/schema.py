"""The names and types of every config key the builders read, checked once at start-up.

The YAML files hold the values (each exactly once); this table holds only names and types, so a
typo inside a YAML file (`trainer.episdoes: 5`), a float in an int field or a string from no
known set is named at once instead of merging silently. Value rules (m > 0, a Hurwitz surface,
q_i >= 0, …) stay with the builders, which all run before a run writes anything. The keys of
plant.truth, plant.model and reference come from the chosen class's dataclass fields.
"""

from __future__ import annotations

import dataclasses
import difflib
import types
import typing
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, Union

from omegaconf import DictConfig, ListConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException
from torch import Tensor

from rlsmc.agent.components import ACTORS, LOSS_FUNCTIONS, LOSSES, SQUASHES
from rlsmc.dynamics.integrate import INTEGRATORS
from rlsmc.dynamics.plants import PLANTS
from rlsmc.dynamics.reference import REFERENCES
from rlsmc.runtime.errors import ConfigError
from rlsmc.sim.coupled import DTYPES
from rlsmc.sim.observation import FEATURES
from rlsmc.sim.transition import BOUND_ON


@dataclasses.dataclass(frozen=True)
class Type:
    """A leaf value's type; `rule` completes the sentence "must be …"."""

    rule: str
    ok: Callable[[Any], bool]


@dataclasses.dataclass(frozen=True)
class Omittable:
    """A key that may be left out (a dataclass field with a default)."""

    spec: Any


# A node is a dict of key -> spec; a spec is a Type, a node, an Omittable, or a function
# (value, path) -> node for nodes whose keys depend on their `name`.
Node = dict[str, Any]


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _is_map(v: Any) -> bool:
    return isinstance(v, dict)


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


INT = Type("an integer", _is_int)
NUM = Type("a number", _is_num)
BOOL = Type("true or false", lambda v: isinstance(v, bool))
STR = Type("a string", lambda v: isinstance(v, str))


def one_of(names: Iterable[str]) -> Type:
    names = tuple(names)
    return Type(f"one of {', '.join(names)}", lambda v: isinstance(v, str) and v in names)


def list_of(item: Type) -> Type:
    return Type(f"a list, each {item.rule}", lambda v: isinstance(v, list) and all(map(item.ok, v)))


def optional(t: Type) -> Type:
    return Type(f"{t.rule} or null", lambda v: v is None or t.ok(v))


def mapping_of(item: Type) -> Type:
    return Type(
        f"a mapping of names to {item.rule}",
        lambda v: isinstance(v, dict) and all(map(item.ok, v.values())),
    )


NUMS = list_of(NUM)
INTS = list_of(INT)
DEVICE = Type("cpu, cuda or cuda:<index>", lambda v: isinstance(v, str) and _is_device(v))


def _is_device(v: str) -> bool:
    kind, _, index = v.partition(":")
    return kind in ("cpu", "cuda") and (not index or index.isdigit())


# -- keys that depend on a name -----------------------------------------------------------------
def dataclass_node(cls: type) -> Node:
    """A node from a dataclass: its init fields, typed by their annotations (Tensor ignored)."""
    hints = typing.get_type_hints(cls)
    node: Node = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        spec = _from_hint(hints[f.name])
        has_default = f.default is not dataclasses.MISSING
        has_default |= f.default_factory is not dataclasses.MISSING
        node[f.name] = Omittable(spec) if has_default else spec
    return node


def _from_hint(hint: Any) -> Type:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if origin in (Union, types.UnionType):
        rest = [a for a in args if a not in (Tensor, type(None))]
        if len(rest) != 1:
            raise TypeError(f"{hint!r}: no config type for this annotation")
        spec = _from_hint(rest[0])
        return optional(spec) if type(None) in args else spec
    if origin in (list, tuple, Sequence):
        return list_of(_from_hint(args[0]))
    known = {bool: BOOL, int: INT, float: NUM, str: STR}
    if hint not in known:
        raise TypeError(f"{hint!r}: no config type for this annotation")
    return known[hint]


def _named(registry: Mapping[str, type], value: dict, path: str) -> type:
    name = value.get("name")
    kind = one_of(registry)
    if not kind.ok(name):
        raise ConfigError(f"{path}.name={_show(name)}: must be {kind.rule}")
    return registry[name]


def _plant(value: dict, path: str) -> Node:
    params = dataclass_node(_named(PLANTS, value, path))
    return {"name": STR, "truth": params, "model": params, "mismatch": NUM}


def _reference(value: dict, path: str) -> Node:
    return {"name": STR, **dataclass_node(_named(REFERENCES, value, path))}


def _actor(value: dict, path: str) -> Node:
    head = {"squash": one_of(SQUASHES), "mu_scale": NUM}
    if value.get("name") == "mlp":  # no SMC head: squash and mu_scale unused (actor.name=mlp)
        head = {k: Omittable(v) for k, v in head.items()}
    return {"name": one_of(ACTORS), "hidden": INTS, "linear": INT, **head}


def _loss(value: dict, path: str) -> Node:
    node = {
        "name": one_of(LOSSES),
        "gamma": NUM,
        "loss_function": one_of(LOSS_FUNCTIONS),
        "bootstrap_on_truncation": BOOL,
    }
    if value.get("name") != "td3":
        return node
    td3 = {"num_qvalue_nets": INT, "policy_delay": INT, "policy_noise": NUM, "noise_clip": NUM}
    return {**node, **td3}


# -- the training config (conf/train.yaml and its groups) ---------------------------------------
TRAIN: Node = {
    "seed": Type("an integer >= 0", lambda v: _is_int(v) and v >= 0),
    "device": DEVICE,
    "threads": Type("an integer >= 1", lambda v: _is_int(v) and v >= 1),
    "debug": BOOL,
    "tags": list_of(STR),
    "eval": {
        "x0": NUMS,
        "xhat0": optional(NUMS),
        "horizon": INT,
        "starts": mapping_of(NUMS),
        "settle_delta": NUM,
        "reach_band": NUM,
    },
    "paths": {"output_dir": STR},
    "plant": _plant,
    "reference": _reference,
    "smc": {
        "surface": NUMS,
        "mu": NUM,
        "oracle_eta": NUM,
        "boundary_layer": {"gain": NUM, "phi": NUM},
        "super_twisting": {"k1": NUM, "k2": NUM},
    },
    "env": {
        "ts": NUM,
        "substeps": INT,
        "integrator": one_of(INTEGRATORS),
        "dtype": one_of(DTYPES),
        "batch_size": INT,
        "horizon": INT,
        "q": NUMS,
        "q_u": NUM,
        "bound": optional(NUM),
        "bound_on": one_of(BOUND_ON),
        "x0": NUMS,
        "xhat0": optional(NUMS),
        "x0_low": optional(NUMS),
        "x0_high": optional(NUMS),
        "features": list_of(one_of(FEATURES)),
        "divergence_bound": NUM,
        "compile": BOOL,
        # checked by rlsmc/dynamics/reference_draws.py
        "reference_draws": Omittable(
            optional(Type("a mapping of references to their draws", _is_map))
        ),
    },
    "uncertainty": {
        "delta_f": {
            "amplitude": NUM,
            "omega": NUM,
            "linear": optional(NUMS),
            "cubic": optional(NUMS),
        },
        "delta_g": {"amplitude": NUM, "omega": NUM, "tanh": optional(NUMS)},
        "disturbance": {"constant": NUM, "amplitude": NUM, "omega": NUM},
        "noise_std": NUM,
        "saturation": optional(NUM),
        "randomise": mapping_of(NUMS),
    },
    "actor": _actor,
    "critic": {"obs_hidden": INTS, "action_hidden": INTS, "joint_hidden": INTS},
    "exploration": {
        "sigma": NUM,
        "theta": NUM,
        "dt": NUM,
        "eps_init": NUM,
        "eps_end": NUM,
        "annealing_steps": INT,
    },
    "loss": _loss,
    "buffer": {"capacity": INT, "batch_size": INT},
    "optim": {
        "actor_lr": NUM,
        "critic_lr": NUM,
        "tau": NUM,
        "weight_decay": NUM,
        "grad_clip": optional(NUM),
        "fused": BOOL,
        "bf16_autocast": BOOL,
    },
    "trainer": {
        "episodes": INT,
        "updates_per_step": INT,
        "warmup_steps": INT,
        "eval_every": INT,
        "threshold_rms_e1": NUM,
        "keep": STR,  # last | best (checked by train)
        "selection_suite": Omittable(optional(STR)),  # conf/suite/ names (checked by train)
        "report_suites": Omittable(list_of(STR)),
        "checkpoint_every": INT,
        "resume": optional(STR),
        "progress": BOOL,
    },
    "logger": {"enabled": BOOL, "figures": BOOL},
    "figures": {
        "write": BOOL,
        "grid": {"x1": NUMS, "x2": NUMS, "points": INT},
        "mismatch_scales": NUMS,
    },
}


def validate_config(cfg: DictConfig, schema: Node = TRAIN) -> None:
    """Raise ConfigError for the first unknown, missing, unresolvable or mistyped key."""
    links: dict[str, str] = {}
    value = _plain(cfg, "", links)
    # Literal values first, so that a bad value is named where it is written (env.horizon), not
    # where an interpolation repeats it (eval.horizon: ${env.horizon}); then the rest.
    _check(value, schema, "", links, literal_only=True)
    _check(value, schema, "", links, literal_only=False)


def _plain(node: Any, path: str, links: dict[str, str]) -> Any:
    """The resolved config as dicts and lists; records interpolations in `links` by path."""
    if isinstance(node, DictConfig):
        keys = [k for k in node.keys() if not (path == "" and k == "hydra")]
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
    return _plain(value, path, links)


def _check(value: Any, spec: Any, path: str, links: dict[str, str], literal_only: bool) -> None:
    if callable(spec) and not isinstance(spec, Type):
        if not isinstance(value, dict):
            raise ConfigError(f"{path}={_show(value)}: must be a config node")
        spec = spec(value, path)
    if isinstance(spec, Type):
        linked = [p for p in links if p == path or p.startswith((f"{path}.", f"{path}["))]
        if literal_only and linked:
            return
        if not spec.ok(value):
            via = f" (from {links[path]})" if path in links else ""
            raise ConfigError(f"{path}={_show(value)}{via}: must be {spec.rule}")
        return
    if not isinstance(value, dict):
        raise ConfigError(
            f"{path}={_show(value)}: must be a config node with keys {', '.join(spec)}"
        )
    for key in value:
        if key not in spec:
            raise ConfigError(
                f"{_join(path, key)}={_show(value[key])}: {_unknown(key, spec, path)}"
            )
    for key, sub in spec.items():
        if key not in value:
            if isinstance(sub, Omittable):
                continue
            raise ConfigError(
                f"{_join(path, key)}: missing (every key of {path or 'the config'} "
                "must be set in its YAML)"
            )
        sub = sub.spec if isinstance(sub, Omittable) else sub
        _check(value[key], sub, _join(path, key), links, literal_only)


def _unknown(key: str, spec: Node, path: str) -> str:
    close = difflib.get_close_matches(str(key), list(spec), n=1)
    hint = f"did you mean {close[0]!r}?" if close else f"known: {', '.join(spec)}"
    return f"unknown key in {path or 'the config'} ({hint})"


def _join(path: str, key: Any) -> str:
    return f"{path}.{key}" if path else str(key)


def _show(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."
