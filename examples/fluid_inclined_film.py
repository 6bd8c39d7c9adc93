"""A viscous film flowing down a plane inclined at 30 degrees: the chute of a
spillway in miniature, and the fluid engine's validation case in SI units.

Water-glycerol-like liquid (nu = 1e-3 m^2/s, rho = 1250 kg/m^3), 1 cm deep,
no-slip bed, free-slip (flat) surface, periodic along and across the slope.
The run starts from rest, writes ParaView files every 1000 steps to
out/fluid_inclined_film/ (open fluid.pvd), and compares the final velocity
profile with the steady analytic one u(z) = g sin(a)/nu (H z - z^2/2).

Run:  /usr/bin/python3 examples/fluid_inclined_film.py   (or yade -n -x ...)
"""
import math
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "plugin"))  # works before installation too

import numpy as np

from rockscour import Fluid

depth = 0.01                       # film depth H [m]
angle = math.radians(30.0)         # inclination of the bed
g = 9.81                           # [m/s^2]
nu, rho = 1e-3, 1250.0             # kinematic viscosity [m^2/s], density [kg/m^3]
cells_deep = 32
dx = depth / cells_deep
u_surface = g * math.sin(angle) * depth ** 2 / (2 * nu)   # analytic surface speed [m/s]

# Axes: x down the slope, z normal to the bed; gravity rotated accordingly.
fluid = Fluid(shape=(16, 8, cells_deep), dx=dx, nu=nu, rho=rho,
              u_lattice=0.05, u_ref=u_surface,          # lattice speed 0.05 <-> u_surface
              collision="mrt",
              gravity=(g * math.sin(angle), 0.0, -g * math.cos(angle)),
              boundaries={"z-": "no_slip", "z+": "free_slip"})

viscous_time = 4 * depth ** 2 / nu                       # ~ steady after a few of these
steps = int(round(2.5 * viscous_time / fluid.dt))
out = os.path.join(HERE, "..", "out", "fluid_inclined_film")
print(f"dx = {dx:.3e} m, dt = {fluid.dt:.3e} s, tau = {fluid.tau:.4f}, "
      f"lattice Mach = {fluid.units.mach:.3f}, {steps} steps ({steps * fluid.dt:.3f} s)")
mass0 = fluid.mass()
fluid.run(steps, vtk_dir=out, vtk_every=1000, basename="fluid")

z = fluid.cell_centres()[2]
exact = g * math.sin(angle) / nu * (depth * z - z ** 2 / 2)
u = fluid.velocity()[0].mean(axis=(1, 2))               # profile averaged over x, y
error = float(np.sqrt(np.sum((u - exact) ** 2) / np.sum(exact ** 2)))
print(f"surface speed: lattice {u[-1]:.5f} m/s, analytic {exact[-1]:.5f} m/s")
print(f"relative L2 error of the velocity profile: {error:.3e}")
print(f"mass change: {abs(fluid.mass() - mass0) / mass0:.2e} (relative)")
print(f"ParaView series: {os.path.normpath(os.path.join(out, 'fluid.pvd'))}")
if error > 0.01:
    sys.exit("validation error above 1%")
