"""The `smc` node (conf/smc/default.yaml), each key declared once with its type and rule
(rlsmc/runtime/keys.py); the builders are in rlsmc/control/__init__.py. The surface's own rules
(one a_i per state, Hurwitz) need the plant's order: validate_surface (rlsmc/control/surface.py)."""

from __future__ import annotations

from rlsmc.runtime.keys import gt, key, node


@node
class BoundaryLayerConfig:
    gain: float = key(gt(0))
    phi: float = key(gt(0))


@node
class SuperTwistingConfig:
    k1: float = key(gt(0))
    k2: float = key(gt(0))


@node
class SMCConfig:
    surface: list[float]
    mu: float = key(gt(0))
    oracle_eta: float = key(gt(0))
    boundary_layer: BoundaryLayerConfig
    super_twisting: SuperTwistingConfig
