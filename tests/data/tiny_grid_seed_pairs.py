"""tiny_grid.py's first program only (clean, its identical copy, NaN lr; 2 seeds): the
multi-process test's grid, half the compiles."""

import dataclasses
import os

from fac_jax.sweep import load_grid

_tiny = load_grid(os.path.join(os.path.dirname(os.path.abspath(__file__)), "tiny_grid.py"))
GRID = dataclasses.replace(_tiny, variants=_tiny.variants[:3])
