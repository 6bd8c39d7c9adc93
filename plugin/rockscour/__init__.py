"""rockscour: polyhedral rock blocks (DEM) and a D3Q27 lattice Boltzmann fluid for YADE.

``from rockscour import *`` gives the fluid (:class:`Fluid`) and, inside YADE,
the engines and helpers of the plugin. The compiled core is ``rockscour._core``.
"""
from . import _core
from ._core import DivergenceError, kokkos_info
from .fluid import Fluid, FACES

__all__ = ["Fluid", "FACES", "DivergenceError", "kokkos_info"]
