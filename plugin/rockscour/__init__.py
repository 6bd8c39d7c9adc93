"""rockscour: polyhedral rock blocks (DEM) and a D3Q27 lattice Boltzmann fluid for YADE.

``from rockscour import *`` gives the fluid (:class:`Fluid`) and, inside YADE,
the engines and helpers of the plugin. The compiled core is ``rockscour._core``.
"""
from . import _core
from ._core import DivergenceError, MachWarning, kokkos_info
from .fluid import Fluid, FACES
from .inlets import Circle, Ellipse, Inlet, Rectangle
from .probes import FacePressure, Probe, Statistics
from . import checkpoint
from .checkpoint import CheckpointError
from .rockmass import IntactRock, Joint, JointSet, Region, RockMass, read_sparkrocks

__all__ = ["Fluid", "FACES", "Inlet", "Rectangle", "Circle", "Ellipse", "Probe", "Statistics", "FacePressure", "DivergenceError", "MachWarning", "kokkos_info", "checkpoint", "CheckpointError", "IntactRock", "Joint", "JointSet",
           "Region", "RockMass", "read_sparkrocks"]

import sys as _sys

if "yade.wrapper" in _sys.modules:  # inside YADE: its engines and body helpers
    from .block_engine import BlockEngine
    from .fluid_engine import FluidEngine
    from .yade_blocks import BlockMat, block, boxBlock, boxWalls, defaultBlockMat, planeWall, rockMass
    from .yade_engine import EngineError
    from .yade_checkpoint import load, save

    __all__ += ["BlockEngine", "BlockMat", "block", "boxBlock", "boxWalls", "defaultBlockMat", "planeWall",
                "rockMass", "EngineError", "FluidEngine"]  # (save and load: rockscour.save, rockscour.load)
