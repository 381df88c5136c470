"""Evaluation suites (conf/suite/, docs/evaluation.md): named sets of cases, each a start
(x0, x̂0), a reference and a true plant, in named groups so aggregates are reported per group.

A suite node:

    name: test
    plant: mass_spring_damper       # optional: the plant class the cases are written for
    groups:
      <group>:
        x0, xhat0, reference, plant  # optional: defaults of the group's cases
        grid: {x1: [lo, hi, n], x2: [lo, hi, n]}   # optional: n1 × n2 starts (x1, x2, 0, …)
        cases: [{name, x0, xhat0, reference, plant}, …]   # optional

x̂0 = x0 unless given. A reference is null (the run's `reference` node) or {name: <an option of
conf/reference/>, <field>: value, …} over that option's YAML. A plant is null (the run's truth)
or {truth: {<field>: value, …}, mismatch: s} over the run's `plant` node: the simulated truth is
model + s·(plant.truth with these absolute values − model), s the case's mismatch or else the
run's plant.mismatch; the model (and so every model-based law) stays the run's.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from omegaconf import DictConfig, OmegaConf

from rlsmc.dynamics.plants import NormalFormPlant, make_plants
from rlsmc.dynamics.reference import REFERENCES, Reference, make_reference
from rlsmc.runtime.errors import ConfigError

CONF = Path(__file__).resolve().parents[2] / "conf"
CASE_KEYS = ("name", "x0", "xhat0", "reference", "plant")
GROUP_KEYS = ("description", "x0", "xhat0", "reference", "plant", "grid", "cases")


@dataclasses.dataclass(frozen=True)
class Case:
    name: str
    group: str
    x0: tuple[float, ...]
    xhat0: tuple[float, ...]
    reference: Reference
    true: NormalFormPlant  # the truth as simulated
    reference_node: dict  # the resolved reference node (name and every field)
    plant_node: dict  # {"truth": the simulated truth's parameters, "mismatch": s}
    label: str  # what the case changes, for tables: "x0", "sine amplitude=1.5", "m=0.68", …

    def key(self) -> tuple:
        return case_key(self.x0, self.xhat0, self.reference, self.true)


@dataclasses.dataclass(frozen=True)
class Grid:
    """A group's grid of starts: case indices [len(x2), len(x1)] into Suite.cases."""

    x1: list[float]
    x2: list[float]
    index: list[list[int]]


@dataclasses.dataclass(frozen=True)
class Suite:
    name: str
    cases: list[Case]
    grids: dict[str, Grid]  # group -> its grid of starts

    @property
    def groups(self) -> list[str]:
        return list(dict.fromkeys(c.group for c in self.cases))


def case_key(x0, xhat0, reference: Reference, true: NormalFormPlant) -> tuple:
    """What identifies a case: its start, its reference's class and fields, its truth's class and
    parameters (two cases with the same key simulate the same thing)."""

    def frozen(v):
        return tuple(frozen(x) for x in v) if isinstance(v, list | tuple) else float(v)

    ref = {f.name: getattr(reference, f.name) for f in dataclasses.fields(reference)}
    return (
        frozen(x0),
        frozen(xhat0),
        type(reference).__name__,
        tuple(sorted((k, frozen(v)) for k, v in ref.items())),
        type(true).__name__,
        tuple(sorted((k, frozen(v)) for k, v in true.params().items())),
    )


def load_suite_node(name: str, where: str) -> dict:
    """A suite by name (conf/suite/<name>.yaml) or by the path of a YAML file; `where` names the
    setting that asked for it (trainer.selection_suite, …)."""
    path = Path(name) if name.endswith((".yaml", ".yml")) else CONF / "suite" / f"{name}.yaml"
    if not path.is_file():
        known = ", ".join(sorted(p.stem for p in (CONF / "suite").glob("*.yaml")))
        raise ConfigError(f"{where}={name}: no suite {path} (known: {known})")
    return _plain(OmegaConf.load(path))


def make_suite(node: Mapping | DictConfig, cfg: DictConfig) -> Suite:
    """The suite's cases, expanded and resolved against the run's config (its plant and
    reference); every rule of the module docstring is checked here, as ConfigError."""
    node = _plain(node)
    _keys(node, ("name", "description", "plant", "groups"), "suite")
    name = node.get("name")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"suite.name={name!r}: must be a non-empty string")
    run_plant = _plain(cfg.plant)
    if node.get("plant") is not None and node["plant"] != run_plant["name"]:
        raise ConfigError(
            f"suite.plant={node['plant']}: suite {name} is written for that plant, the run's"
            f" plant is {run_plant['name']}"
        )
    groups = node.get("groups")
    if not isinstance(groups, dict) or not groups:
        raise ConfigError(f"suite.groups={groups!r}: must be a mapping of group names to groups")
    resolver = _Resolver(run_plant, _plain(cfg.reference))
    cases: list[Case] = []
    grids: dict[str, Grid] = {}
    for group, spec in groups.items():
        where = f"suite.groups.{group}"
        if not isinstance(spec, dict):
            raise ConfigError(f"{where}={spec!r}: must be a mapping")
        _keys(spec, GROUP_KEYS, where)
        if spec.get("grid") is None and not spec.get("cases"):
            raise ConfigError(f"{where}: needs a grid or cases")
        defaults = {k: spec[k] for k in ("x0", "xhat0", "reference", "plant") if k in spec}
        if spec.get("grid") is not None:
            x1, x2 = _grid_axes(spec["grid"], f"{where}.grid")
            index = []
            for b in x2:
                index.append([])
                for a in x1:
                    index[-1].append(len(cases))
                    case = {**defaults, "x0": [a, b], "name": f"{group}[x1={a:g},x2={b:g}]"}
                    cases.append(resolver.case(case, group, f"{where}.grid", grid=True))
            grids[group] = Grid(list(x1), list(x2), index)
        for i, case in enumerate(spec.get("cases") or []):
            if not isinstance(case, dict):
                raise ConfigError(f"{where}.cases[{i}]={case!r}: must be a mapping")
            _keys(case, CASE_KEYS, f"{where}.cases[{i}]")
            merged = {**defaults, "name": f"{group}[{i}]", **case}
            cases.append(resolver.case(merged, group, f"{where}.cases[{i}]"))
    seen: dict[str, str] = {}
    for case in cases:
        if case.name in seen:
            raise ConfigError(f"suite.groups.{case.group}: case name {case.name!r} is used twice")
        seen[case.name] = case.group
    return Suite(name, cases, grids)


class _Resolver:
    """Resolves a case's start, reference and plant against the run's plant and reference."""

    def __init__(self, run_plant: dict, run_reference: dict) -> None:
        self.run_plant, self.run_reference = run_plant, run_reference
        self.true, self.model = make_plants(run_plant)
        self.order = self.true.order

    def case(self, node: dict, group: str, where: str, grid: bool = False) -> Case:
        x0 = self._start(node.get("x0"), f"{where}.x0", pad=grid)
        xhat0 = x0 if node.get("xhat0") is None else self._start(node["xhat0"], f"{where}.xhat0")
        ref_node, reference, ref_label = self._reference(node.get("reference"), where)
        true, mismatch, plant_label = self._plant(node.get("plant"), where)
        labels = [lbl for lbl in (ref_label, plant_label) if lbl]
        return Case(
            name=str(node["name"]),
            group=group,
            x0=x0,
            xhat0=xhat0,
            reference=reference,
            true=true,
            reference_node=ref_node,
            plant_node={"truth": true.params(), "mismatch": mismatch},
            label=", ".join(labels) or "start only",
        )

    def _start(self, value, where: str, pad: bool = False) -> tuple[float, ...]:
        ok = isinstance(value, list) and all(_is_num(v) and math.isfinite(v) for v in value)
        if pad and ok and self.order < 2:
            raise ConfigError(f"{where}: a grid needs a plant of order >= 2 (order {self.order})")
        if pad and ok:
            value = list(value) + [0.0] * (self.order - len(value))
        if not ok or len(value) != self.order:
            raise ConfigError(f"{where}={value!r}: needs {self.order} finite numbers")
        return tuple(float(v) for v in value)

    def _reference(self, value, where: str) -> tuple[dict, Reference, str]:
        if value is None:
            node = dict(self.run_reference)
            return node, make_reference(node), ""
        where = f"{where}.reference"
        if not isinstance(value, dict) or value.get("name") not in REFERENCES:
            name = value.get("name") if isinstance(value, dict) else value
            raise ConfigError(f"{where}.name={name!r}: must be one of {', '.join(REFERENCES)}")
        path = CONF / "reference" / f"{value['name']}.yaml"
        base = _plain(OmegaConf.load(path)) if path.is_file() else {"name": value["name"]}
        node = {**base, **value}
        reference = _prefixed(make_reference, node, "reference.", where)
        given = " ".join(f"{k}={_show(v)}" for k, v in value.items() if k != "name")
        return node, reference, f"{value['name']} {given}".strip()

    def _plant(self, value, where: str) -> tuple[NormalFormPlant, float, str]:
        run_scale = float(self.run_plant.get("mismatch", 1.0))
        if value is None:
            return self.true, run_scale, ""
        where = f"{where}.plant"
        if not isinstance(value, dict):
            raise ConfigError(f"{where}={value!r}: must be a mapping with truth and/or mismatch")
        _keys(value, ("truth", "mismatch"), where)
        truth = value.get("truth") or {}
        if not isinstance(truth, dict):
            raise ConfigError(f"{where}.truth={truth!r}: must be a mapping of parameters")
        node = dict(self.run_plant)
        node["truth"] = {**node["truth"], **truth}
        if value.get("mismatch") is not None:
            node["mismatch"] = value["mismatch"]
        true, _ = _prefixed(make_plants, node, "plant.", where)
        label = [f"{k}={_show(v)}" for k, v in truth.items()]
        if value.get("mismatch") is not None:
            label.append(f"mismatch={_show(value['mismatch'])}")
        return true, float(node["mismatch"]), " ".join(label)


def _grid_axes(spec, where: str) -> tuple[list[float], list[float]]:
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}={spec!r}: must be {{x1: [lo, hi, n], x2: [lo, hi, n]}}")
    _keys(spec, ("x1", "x2"), where)
    axes = []
    for key in ("x1", "x2"):
        v = spec.get(key)
        ok = isinstance(v, list) and len(v) == 3 and all(_is_num(x) for x in v)
        if not ok or not (v[0] < v[1] and isinstance(v[2], int) and v[2] >= 2):
            raise ConfigError(
                f"{where}.{key}={v!r}: must be [low, high, points] with low < high, points >= 2"
            )
        axes.append([float(x) for x in np.linspace(float(v[0]), float(v[1]), int(v[2]))])
    return axes[0], axes[1]


def _prefixed(build, node: dict, prefix: str, where: str):
    """build(node), with its ConfigError's leading `prefix` key placed under `where`."""
    try:
        return build(node)
    except ConfigError as err:
        msg = str(err)
        raise ConfigError(
            f"{where}.{msg[len(prefix) :]}" if msg.startswith(prefix) else f"{where}: {msg}"
        ) from None


def _keys(node: dict, allowed, where: str) -> None:
    _check_keys({str(k): v for k, v in node.items()}, allowed, where)


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def _show(v: Any) -> str:
    return f"{v:g}" if _is_num(v) else str(v)


def _plain(node) -> Any:
    if isinstance(node, DictConfig) or OmegaConf.is_config(node):
        return OmegaConf.to_container(node, resolve=True)
    return dict(node) if isinstance(node, Mapping) else node


def _check_keys(node: dict, allowed, where: str) -> None:
    unknown = sorted(set(node) - set(allowed))
    if unknown:
        raise ConfigError(
            f"{where}.{unknown[0]}: unknown key (allowed: {', '.join(sorted(allowed))})"
        )
