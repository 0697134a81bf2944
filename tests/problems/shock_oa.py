"""Test scene: the shock problem declared as a 2D scene (with orbital advection)."""
from gridisc.scene.loader import get

_shock = get("shock").module
PHYSICS = _shock.PHYSICS + ("orbital_advection",)
Params = _shock.Params
DEFAULTS = _shock.DEFAULTS
initial_state = _shock.initial_state
analyse = _shock.analyse
