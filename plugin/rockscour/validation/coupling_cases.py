"""Validation cases of the fluid-solid coupling (partially saturated cells,
``Fluid.couple``): rigid bodies held in a D3Q27 flow, their hydrodynamic force
or torque against a published reference.

Everything is in lattice units (dx = dt = rho = 1, nu = (tau - 1/2)/3). Each
function runs the flow to a steady state, judged by the relative change of
the measured quantity between successive chunks of steps (``run_to_steady``),
and returns a dict: the measured value, the reference, the relative error,
the resolution, the domain, tau, steps and the wall time of the time loop.

  sphere_array_drag       simple cubic array of spheres, Stokes flow driven by a
                          body force (Zick & Homsy 1982, Sangani & Acrivos 1982)
  rotating_sphere_torque  sphere spinning in still fluid, creeping flow,
                          8 pi mu R^3 omega (periodic-image correction 1/(1 - c))
  sphere_drag             fixed sphere in a uniform stream, Re 1..100, against
                          Schiller & Naumann's drag coefficient
  cube_drag               fixed cube face-on in a uniform stream, Re 10..100, against
                          Hoelzer & Sommerfeld 2008 (Haider & Levenspiel 1989)
  hydrostatic_force       body in still water with gravity: Archimedes
  fixed_block_force       irregular convex hexahedron held in a duct flow at
                          several resolutions (observed order of convergence)
  momentum_exchange       free sphere and turned block in a periodic box, integrated
                          with the returned forces: fluid + bodies momentum kept

Symmetry planes: a free-slip face of this lattice is a specular (mirror)
reflection half-way between the boundary cell centre and its image, so a body
mirror-symmetric about a face plane that is centred *on* that plane is exactly
the full problem mirrored (checked: the torque of case b on a half box equals
the full periodic box's to round-off). Cases b and c use it to halve/quarter
the cost; the force (torque) of the cut body is scaled back up.
"""
import math
import time

import numpy as np

from .. import _core
from ..blocks import rotate, rotation_quaternion
from ..fluid import Fluid

VERBOSE = False  # print every chunk of run_to_steady (for exploring set-ups)

IDENTITY = np.array([[1.0, 0.0, 0.0, 0.0]])
ZERO = np.zeros((1, 3))


# --------------------------------------------------------------------------- references

def sangani_acrivos_k(c):
    """Drag factor K = F / (6 pi mu R U) of a simple cubic array of spheres at solid
    fraction c (Sangani & Acrivos 1982, series fitted to Zick & Homsy 1982; U the
    superficial velocity, F the force per sphere = -dp/dx L^3)."""
    s = c ** (1.0 / 3.0)
    return 1.0 / (1 - 1.7601 * s + c - 1.5593 * c ** 2 + 3.9799 * c ** (8 / 3) - 3.0734 * c ** (10 / 3))


def schiller_naumann_cd(re):
    """Cd = 24/Re (1 + 0.15 Re^0.687) (Schiller & Naumann 1933)."""
    return 24.0 / re * (1.0 + 0.15 * re ** 0.687)


def clift_grace_weber_cd(re):
    """The standard drag curve of Clift, Grace & Weber (1978, table 5.2), 0.01 < Re <= 260:
    a second opinion on Schiller & Naumann (which lies 2.6% below it at Re = 10)."""
    w = math.log10(re)
    if re <= 20:
        return 24.0 / re * (1 + 10 ** (-0.881 + 0.82 * w - 0.05 * w * w))
    return 24.0 / re * (1 + 10 ** (-0.7133 + 0.6305 * w))


# A cube face-on to the stream: sphericity (area of the equal-volume sphere over
# the cube's, pi^(1/3) 6^(2/3) / 6), crosswise sphericity (cross-section of the
# equal-volume sphere, pi d_v^2 / 4 = 1.2090 a^2, over the cube's projected area
# a^2) and lengthwise sphericity (the same cross-section over half the surface
# minus the longitudinal projection, 3 a^2 - a^2), as Hoelzer & Sommerfeld define them.
CUBE_EDGE_OVER_DV = (math.pi / 6.0) ** (1.0 / 3.0)
CUBE_FACE_ON = {"sphericity": math.pi ** (1 / 3) * 6 ** (2 / 3) / 6,
                "crosswise": math.pi / 4 / CUBE_EDGE_OVER_DV ** 2,
                "lengthwise": math.pi / 4 / CUBE_EDGE_OVER_DV ** 2 / 2}


def holzer_sommerfeld_cd(re, sphericity, crosswise, lengthwise):
    """Drag coefficient of a non-spherical particle, Hoelzer & Sommerfeld 2008
    (Powder Technol. 184, 361-365, eq. 9), Re and Cd on the equal-volume sphere's
    diameter and cross-section; its mean deviation from their 2061 measurements of
    all shapes is 14.1 % (for a sphere it gives 0.962 at Re 100, Schiller & Naumann
    1.092): a correlation, good to about 10 %, not an exact reference."""
    phi = sphericity
    return (8.0 / (re * math.sqrt(lengthwise)) + 16.0 / (re * math.sqrt(phi)) + 3.0 / (math.sqrt(re) * phi ** 0.75)
            + 0.4210 * 10.0 ** (0.4 * (-math.log10(phi)) ** 0.2) / crosswise)


def haider_levenspiel_cd(re, sphericity):
    """Drag coefficient of an isometric non-spherical particle, Haider & Levenspiel
    1989 (Powder Technol. 58, 63-70, eq. 10), Re and Cd on the equal-volume sphere;
    fitted to freely falling particles of all orientations (rms deviation 2-5 % for
    isometric shapes)."""
    phi = sphericity
    a = math.exp(2.3288 - 6.4581 * phi + 2.4486 * phi * phi)
    b = 0.0964 + 0.5565 * phi
    c = math.exp(4.905 - 13.8944 * phi + 18.4222 * phi * phi - 10.2599 * phi ** 3)
    d = math.exp(1.4681 + 12.2584 * phi - 20.7322 * phi * phi + 15.8855 * phi ** 3)
    return 24.0 / re * (1.0 + a * re ** b) + c * re / (re + d)


# --------------------------------------------------------------------------- helpers

def run_to_steady(coupling, measure, chunk, rel_tol, max_steps, min_chunks=3):
    """Advance ``coupling`` in chunks of ``chunk`` steps, calling ``measure()`` after
    each (it may read coupling.forces, the mean over the chunk); it returns a number,
    or a tuple whose first entry is the value and every entry must settle. Steady when
    the relative change between successive chunks is <= rel_tol twice in a row.

    Returns dict(value, steps, seconds (time loop only), converged, drift (the last
    relative change), tail (geometric estimate of the change still to come,
    |d_n| r / (1 - r) with r = d_n / d_{n-1}, None when the changes do not shrink
    geometrically), history)."""
    history, others, seconds, steps = [], [], 0.0, 0
    converged = False

    def change(series, k):
        return abs(series[k] - series[k - 1]) / max(abs(series[k]), 1e-300)

    while steps < max_steps:
        n = min(chunk, max_steps - steps)
        t0 = time.perf_counter()
        coupling.advance(n)
        seconds += time.perf_counter() - t0
        steps += n
        m = measure()
        m = [float(v) for v in (m if isinstance(m, (tuple, list)) else (m,))]
        history.append(m[0])
        others.append(m)
        if VERBOSE:
            print(f"    steps {steps:7d}  value {' '.join(f'{v:.6g}' for v in m)}  ({seconds:.1f} s)", flush=True)
        if len(history) >= max(min_chunks, 3):
            columns = [[row[i] for row in others] for i in range(len(m))]
            if all(change(c, -1) <= rel_tol and change(c, -2) <= rel_tol for c in columns):
                converged = True
                break
    drift = tail = None
    if len(history) >= 2:
        drift = abs(history[-1] - history[-2]) / max(abs(history[-1]), 1e-300)
    if len(history) >= 3:
        a, b = history[-2] - history[-3], history[-1] - history[-2]
        if a != 0 and 0 < b / a < 1:
            r = b / a
            tail = abs(b) * r / (1 - r) / max(abs(history[-1]), 1e-300)
    return {"value": history[-1], "steps": steps, "seconds": seconds, "converged": converged,
            "drift": drift, "tail": tail, "history": history}


def acoustic_chunk(length, at_least):
    """Chunk of steps for a duct of ``length`` cells from a velocity inlet to a pressure
    outlet: a whole number of periods of its slowest sound wave (a quarter-wave
    resonator, period 4 length / c_s, c_s = 1/sqrt(3)), at least ``at_least`` steps.
    The uniform start rings that wave for thousands of steps, with an amplitude in the
    force of ~0.2 %; means over whole periods do not see it (nor its odd harmonics)."""
    period = 4.0 * math.sqrt(3.0) * length
    return int(round(period * max(1, math.ceil(at_least / period))))


def _states(coupling, centre, spin=(0.0, 0.0, 0.0)):
    coupling.set_states(np.array([centre], float), IDENTITY, ZERO, np.array([spin], float))


def _nu(tau):
    return (tau - 0.5) / 3.0


def _uniform(fluid, velocity):
    nx, ny, nz = fluid.shape
    u = np.zeros((3, nz, ny, nx))
    for a in range(3):
        u[a] = velocity[a]
    fluid.initialise(velocity=u)


def _start(fluid, velocity, start):
    """Uniform ``velocity``, or ``start`` = (velocity / |velocity|, density) fields of
    the same box at another resolution, resampled to this grid."""
    if start is None:
        _uniform(fluid, velocity)
        return
    nx, ny, nz = fluid.shape
    scaled, density = (_resample(field, (nz, ny, nx)) for field in start)
    fluid.initialise(velocity=scaled * float(np.linalg.norm(velocity)), density=density)


# --------------------------------------------------------------------------- a. sphere array

def sphere_array_drag(cells=24, radius_ratio=0.2, tau=0.7, collision="mrt", reynolds=0.1, gravity=None,
                      subsamples=4, chunk=None, rel_tol=1e-4, max_steps=60000, start_at_guess=True,
                      weighting="holdych", solid_operator="bounce_back"):
    """Stokes drag of a simple cubic array: one sphere of radius ``radius_ratio * cells``
    at the centre of a periodic cube of ``cells``^3, fluid driven by a body force g
    along x (the fluid share of each cell only, as the coupling applies it): g, or by
    default the g that makes Re = 2 R U / nu = ``reynolds`` if K were the reference's
    (g = 3 pi nu^2 K Re / L^3), the same creeping flow at every resolution (a fixed g
    gives U ~ L^2: Re 2.4 at L = 60 for g = 1e-6; at L = 24, Re 2.5 raises K by 0.75 %
    over Re 0.1).

    The force per sphere of the pressure-driven array (Zick & Homsy's F = -dp/dx L^3,
    with -dp/dx = rho g here) includes the 'buoyancy' of the mean pressure gradient on
    the sphere, g V_s, which the body-force-driven box has not got: the coupling's
    hydrodynamic force balances the body force on the fluid, F = g (L^3 - V_s), so
    F_zh = F / (1 - c) (without it K is low by c). U is the superficial velocity, the
    mean over the box. Measured
    K = F_zh / (6 pi mu R U) against sangani_acrivos_k(c). Also returned:
    k_driving = g L^3 / (6 pi mu R U) (the driving force instead of the coupling's;
    equal at a converged steady state up to how the partially covered cells share
    the body force), k_raw (no 1/(1 - c)), and the momentum balance F / (g sum(1 - B))
    (B the coupling's solid weight per cell: 1 at a steady state)."""
    L = int(cells)
    R = radius_ratio * L
    nu = _nu(tau)
    c = 4.0 / 3.0 * math.pi * R ** 3 / L ** 3
    stokes = 6 * math.pi * nu * R  # times U
    if gravity is None:
        gravity = 3 * math.pi * nu * nu * sangani_acrivos_k(c) * reynolds / L ** 3
    f = Fluid((L, L, L), dx=1.0, nu=nu, rho=1.0, dt=1.0, gravity=(gravity, 0.0, 0.0), collision=collision,
              solid_weighting=weighting, solid_operator=solid_operator)
    if start_at_guess:
        # Start with the mean velocity the reference K predicts (uniform outside the
        # sphere, at rest inside): skips most of the slow spin-up of the mean flow (time
        # constant L^3 / (6 pi nu R K), 6700 steps at L = 60); the steady state of this
        # linear problem does not depend on the start.
        x = np.arange(L) + 0.5 - L / 2
        outside = (x[:, None, None] ** 2 + x[None, :, None] ** 2 + x[None, None, :] ** 2) > R * R
        u = np.zeros((3, L, L, L))
        u[0][outside] = gravity * L ** 3 / (stokes * sangani_acrivos_k(c)) * L ** 3 / outside.sum()
        f.initialise(velocity=u)
    cpl = f.couple(subsamples=subsamples)
    cpl.add_sphere(R)
    _states(cpl, (L / 2, L / 2, L / 2))

    def k():  # K, and the mean velocity (its slow spin-up must be over as well)
        u = f.velocity()[0].mean()
        return cpl.forces[0, 0] / (1 - c) / (stokes * u), u

    if chunk is None:  # the spin-up time grows as L^2 / nu: so does the chunk (100 steps at L = 24)
        chunk = max(100, int(round(100 * (L / 24) ** 2)))
    run = run_to_steady(cpl, k, chunk, rel_tol, max_steps)
    u = float(f.velocity()[0].mean())
    force = float(cpl.forces[0, 0])
    ref = sangani_acrivos_k(c)
    return {"case": "sphere_array_drag", "cells": L, "radius": R, "diameter_cells": 2 * R,
            "solid_fraction": c, "tau": tau, "collision": collision, "weighting": weighting,
            "gravity": gravity, "k": run["value"], "k_ref": ref, "error": run["value"] / ref - 1,
            "k_raw": force / (stokes * u), "k_driving": gravity * L ** 3 / (stokes * u),
            "force": force, "velocity": u, "reynolds": 2 * R * u / nu,
            "force_balance": force / (gravity * (L ** 3 - cpl.covered_volume(0))),
            "momentum_balance": force / (gravity * _fluid_share(L, R, subsamples, tau, weighting)),
            "steps": run["steps"], "seconds": run["seconds"], "cell_updates": L ** 3 * run["steps"],
            "converged": run["converged"], "drift": run["drift"], "tail": run["tail"]}


def _fluid_share(L, R, subsamples, tau, weighting):
    """sum over the cells of 1 - B, B the solid weight of the coupling (Holdych's or
    linear), for a sphere at the centre of a periodic L^3 box: the volume the body
    force acts on. At a steady state the coupling's force must equal g times this."""
    cover = _core.SolidCoverage((L, L, L), (0.0, 0.0, 0.0), 1.0, (True, True, True), subsamples)
    cover.add_sphere(R)
    cover.update(np.array([[L / 2, L / 2, L / 2]]), IDENTITY)
    eps = np.asarray(cover.fractions)[:, 0]
    b = eps if weighting == "linear" else eps * (tau - 0.5) / ((1 - eps) + (tau - 0.5))
    return L ** 3 - float(b.sum())


# --------------------------------------------------------------------------- b. rotating sphere

def rotating_sphere_torque(radius=8.0, cells=32, tau=0.8, collision="mrt", surface_speed=2e-3,
                           subsamples=4, chunk=100, rel_tol=1e-4, max_steps=20000, weighting="holdych", solid_operator="bounce_back"):
    """Torque on a sphere spinning at omega about z in still fluid: a simple cubic
    array of period ``cells`` (periodic box), computed on its half z >= 0 (free-slip
    faces at z = 0 through the centre and z = cells/2, exact mirror planes of the
    array). Re = omega R^2 / nu = surface_speed R / nu.

    Unbounded reference T0 = 8 pi mu R^3 omega. The periodic images add a
    counter-rotation: the mean vorticity of a periodic box is zero, and the
    spinning sphere's own (2 omega over 4/3 pi R^3, equal to T/(3 mu)) must be
    offset by a uniform background vorticity -T/(3 mu L^3), a rigid rotation
    -T/(6 mu L^3) the sphere spins against; the lattice sums of the rotlet images'
    velocity and velocity gradient vanish at the centre by cubic symmetry. So
    T = 8 pi mu R^3 (omega + T / (6 mu L^3)), T = T0 / (1 - c), c = 4/3 pi R^3 / L^3
    (first order; the next terms come from higher multipoles). The case returns the
    error against T0 / (1 - c) ('error') and against T0 ('error_unbounded')."""
    L = int(cells)
    if L % 2:
        raise ValueError("cells must be even (the half box is cells/2 high)")
    nu = _nu(tau)
    omega = surface_speed / radius
    f = Fluid((L, L, L // 2), dx=1.0, nu=nu, rho=1.0, dt=1.0, collision=collision, solid_weighting=weighting, solid_operator=solid_operator,
              boundaries={"z-": "free_slip", "z+": "free_slip"})
    cpl = f.couple(subsamples=subsamples)
    cpl.add_sphere(radius)
    _states(cpl, (L / 2, L / 2, 0.0), spin=(0.0, 0.0, omega))
    run = run_to_steady(cpl, lambda: -2.0 * cpl.torques[0, 2], chunk, rel_tol, max_steps)
    c = 4.0 / 3.0 * math.pi * radius ** 3 / L ** 3
    t0 = 8 * math.pi * nu * radius ** 3 * omega
    ref = t0 / (1 - c)
    return {"case": "rotating_sphere_torque", "radius": radius, "diameter_cells": 2 * radius,
            "cells": L, "domain": [L, L, L // 2], "solid_fraction": c, "tau": tau,
            "collision": collision, "weighting": weighting, "omega": omega, "reynolds": omega * radius ** 2 / nu,
            "torque": run["value"], "torque_ref": ref, "torque_unbounded": t0,
            "error": run["value"] / ref - 1, "error_unbounded": run["value"] / t0 - 1,
            "steps": run["steps"], "seconds": run["seconds"], "cell_updates": L * L * (L // 2) * run["steps"],
            "converged": run["converged"], "drift": run["drift"], "tail": run["tail"]}


# --------------------------------------------------------------------------- c. sphere in a stream

def sphere_drag(re, diameter=8.0, **kwargs):
    """Drag coefficient of a fixed sphere of ``diameter`` cells in a uniform stream
    against Schiller & Naumann (and Clift, Grace & Weber): ``drag_in_duct`` with a
    sphere. At Re 10 the partially saturated sphere acts slightly small (Cd rises
    with D); at Re 100 (tau ~ 0.52) Cd is high and falls about as 1/D. The ducts the
    tests use: SPHERE_DRAG_DUCTS."""
    D = float(diameter)
    r = drag_in_duct(re, D, lambda cpl: cpl.add_sphere(D / 2), **kwargs)
    return {**r, "case": "sphere_drag", "cd_ref": schiller_naumann_cd(re), "error": r["cd"] / schiller_naumann_cd(re) - 1,
            "cd_cgw": clift_grace_weber_cd(re), "error_cgw": r["cd"] / clift_grace_weber_cd(re) - 1}


def cube_drag(re, diameter=10.0, **kwargs):
    """Drag coefficient of a fixed cube face-on to a uniform stream (``drag_in_duct``;
    ``diameter`` = d_v, the equal-volume sphere's diameter in cells, edge 0.806 d_v,
    so its faces cut cells) against Hoelzer & Sommerfeld 2008 with the face-on
    sphericities (CUBE_FACE_ON), and Haider & Levenspiel 1989 (free fall, any
    orientation) as a second opinion."""
    edge = CUBE_EDGE_OVER_DV * float(diameter)
    normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    r = drag_in_duct(re, diameter, lambda cpl: cpl.add_polyhedron(normals, np.full(6, edge / 2)), **kwargs)
    ref = holzer_sommerfeld_cd(re, **CUBE_FACE_ON)
    hl = haider_levenspiel_cd(re, CUBE_FACE_ON["sphericity"])
    return {**r, "case": "cube_drag", "edge_cells": edge, "cd_ref": ref, "error": r["cd"] / ref - 1,
            "cd_hl": hl, "error_hl": r["cd"] / hl - 1}


def drag_in_duct(re, diameter, add_body, u_lattice=0.05, tau_max=1.0, half_width=6.0, upstream=7.0,
                 downstream=8.0, collision="mrt", subsamples=4, chunk=None, rel_tol=5e-4,
                 max_steps=60000, weighting="holdych", solid_operator="bounce_back", start=None,
                 keep_fields=False):
    """Drag coefficient of a fixed body, mirror-symmetric about the planes y = 0 and
    z = 0, in a uniform stream U along x. ``add_body(coupling)`` adds it (centred at
    the origin); ``diameter`` D (cells) is its reference length: Re = U D / nu and
    Cd = F_x / (1/2 rho U^2 pi D^2 / 4) (for a non-spherical body, D is the
    diameter of the sphere of equal volume). Duct: velocity inlet at x = 0
    (``upstream`` diameters before the centre), pressure outlet ``downstream``
    diameters behind it, free-slip side walls; computed on its quarter y, z >= 0
    (free-slip faces through the centre), i.e. a full duct of side 2 half_width
    diameters; F_x = 4 x the quarter's force. The fluid starts uniform at U.

    U = u_lattice unless the viscosity nu = U D / Re would give tau > tau_max, then
    U is lowered to keep tau = tau_max. Confinement (side walls, inlet) raises the
    drag. ``start`` and ``keep_fields`` as in fixed_block_force (a warm start from
    another resolution's steady fields; only the time to the steady state depends
    on it)."""
    D = float(diameter)
    U = float(u_lattice)
    nu = U * D / re
    if 3 * nu + 0.5 > tau_max:
        nu = _nu(tau_max)
        U = re * nu / D
    tau = 3 * nu + 0.5
    nx = int(round((upstream + downstream) * D))
    ny = nz = int(round(half_width * D))
    x0 = upstream * D
    # max_mach 0.15: the impulsive start's pressure wave briefly lifts cells near the body
    # past Mach 0.1 (0.1004 seen at U = 0.05, Mach 0.087) before the flow settles below it.
    f = Fluid((nx, ny, nz), dx=1.0, nu=nu, rho=1.0, dt=1.0, collision=collision, solid_weighting=weighting,
              solid_operator=solid_operator, max_mach=0.15,
              boundaries={"x-": ("velocity_inlet", (U, 0.0, 0.0)), "x+": ("pressure_outlet", 0.0),
                          "y-": "free_slip", "y+": "free_slip", "z-": "free_slip", "z+": "free_slip"})
    _start(f, (U, 0.0, 0.0), start)
    cpl = f.couple(subsamples=subsamples)
    add_body(cpl)
    _states(cpl, (x0, 0.0, 0.0))
    dynamic = 0.5 * U * U * math.pi * D * D / 4
    if chunk is None:
        chunk = acoustic_chunk(nx, 2 * D / U)
    run = run_to_steady(cpl, lambda: 4.0 * cpl.forces[0, 0] / dynamic, chunk, rel_tol, max_steps)
    cells = nx * ny * nz
    fields = {"fields": (f.velocity() / U, f.density())} if keep_fields else {}
    return {**fields, "reynolds": re, "diameter_cells": D, "u_lattice": U, "tau": tau,
            "collision": collision, "weighting": weighting, "solid_operator": solid_operator,
            "domain": [nx, ny, nz], "full_duct_diameters": [upstream + downstream, 2 * half_width, 2 * half_width],
            "upstream": upstream, "downstream": downstream, "half_width": half_width,
            "blockage": math.pi / 4 / (2 * half_width) ** 2,  # of the equal-volume sphere
            "cd": run["value"], "steps": run["steps"], "seconds": run["seconds"], "cells": cells,
            "cell_updates": cells * run["steps"], "chunk": chunk,
            "converged": run["converged"], "drift": run["drift"], "tail": run["tail"]}


# Quarter ducts of the tests (free-slip symmetry planes through the centre), sizes in
# sphere diameters D; tests/test_coupling_validation.py has what each gives.
SPHERE_DRAG_DUCTS = {
    1: dict(half_width=6.0, upstream=7.0, downstream=5.0),
    10: dict(half_width=6.0, upstream=7.0, downstream=5.0),
    100: dict(half_width=3.0, upstream=5.0, downstream=5.0),
}


# --------------------------------------------------------------------------- d. block in a duct

def irregular_hexahedron():
    """Unit normals and offsets (about its centroid) of an irregular convex hexahedron
    of volume 1: six planes, none along a grid axis."""
    normals = np.array([[1, 0.25, 0.1], [-1, 0.15, -0.05], [0.1, 1, -0.2],
                        [-0.05, -1, 0.3], [0.2, 0.1, 1], [-0.15, 0.05, -1]], float)
    offsets = np.array([0.50, 0.45, 0.55, 0.48, 0.46, 0.52])
    block = _core.ConvexBlock.from_planes(normals, offsets)
    scale = 1.0 / block.volume ** (1.0 / 3.0)
    return np.array(block.normals), np.array(block.distances_from_centroid) * scale


def random_hexahedron(rng, size):
    """Planes (unit normals, offsets about the centre) of an irregular convex hexahedron
    about ``size`` cells across, drawn from ``rng``: the cube's normals tilted by up to
    0.2, offsets size/2 x 0.8..1.2 (the coupling benchmark's and thread test's blocks)."""
    normals = np.vstack([np.eye(3), -np.eye(3)]) + rng.uniform(-0.2, 0.2, (6, 3))
    normals /= np.linalg.norm(normals, axis=1)[:, None]
    return normals, size / 2 * rng.uniform(0.8, 1.2, 6)


# --------------------------------------------------------------------------- e. hydrostatics

def body_of(shape, size):
    """(normals, offsets, volume) of a body of ``size`` cells: 'sphere' (diameter;
    normals None, offsets the radius), 'cube' (edge), 'hexahedron'
    (irregular_hexahedron of volume size^3)."""
    if shape == "sphere":
        return None, 0.5 * size, math.pi / 6 * size ** 3
    if shape == "cube":
        return np.vstack([np.eye(3), -np.eye(3)]), np.full(6, 0.5 * size), float(size) ** 3
    if shape == "hexahedron":
        normals, offsets = irregular_hexahedron()
        return normals, offsets * size, float(size) ** 3
    raise ValueError(f"shape = {shape!r}: 'sphere', 'cube' or 'hexahedron'")


TURN = np.array([[0.8924, 0.2391, 0.3121, 0.2209]])  # a turn off every grid axis (normalised below)
TURN /= np.linalg.norm(TURN)


def hydrostatic_force(shape="cube", size=8.0, tau=0.8, collision="mrt", hydrostatics="superposed",
                      weighting="holdych", solid_operator="bounce_back", gravity=1e-5, tilt=30.0,
                      on_wall=False, rel_tol=1e-5, max_steps=40000, subsamples=4):
    """A body held in a closed box of still water (no-slip faces, 3 ``size`` wide),
    turned off the grid axes, the fluid's gravity tilted ``tilt`` degrees from -z in
    x-z. At rest the force must be Archimedes' -rho V g (V the exact volume) and the
    torque about the centroid zero. Returns the force's error against it (|F - F_A| /
    |F_A|), its component along g over |F_A| ('ratio'), and the torque over |F_A| size.

    ``on_wall``: the body rests on the bed z = 0 (its lowest point 0.25 cells above it,
    inside the bed's cells) instead of floating at the centre; gravity then points
    straight down (tilt ignored): full uplift is -rho V g, no uplift at all (water
    kept from under the body) the pressure on its upper faces alone."""
    normals, offsets, volume = body_of(shape, size)
    L = int(round(3 * size))
    angle = math.radians(0.0 if on_wall else tilt)
    g = np.array([gravity * math.sin(angle), 0.0, -gravity * math.cos(angle)])
    f = Fluid((L, L, L), dx=1.0, nu=_nu(tau), rho=1.0, dt=1.0, collision=collision, gravity=tuple(g),
              hydrostatics=hydrostatics, solid_weighting=weighting, solid_operator=solid_operator,
              boundaries={face: "no_slip" for face in ("x-", "x+", "y-", "y+", "z-", "z+")})
    if hydrostatics == "lattice":  # start from the hydrostatic state: only the body's disturbance has to settle
        x = np.arange(L) + 0.5 - L / 2
        f.initialise(density=1.0 + 3.0 * (g[0] * x[None, None, :] + g[2] * x[:, None, None]))
    cpl = f.couple(subsamples=subsamples)
    turn = IDENTITY if shape == "sphere" else TURN
    if normals is None:
        cpl.add_sphere(offsets)
    else:
        cpl.add_polyhedron(normals, offsets)
    centre = np.array([L / 2 + 0.31, L / 2 + 0.17, L / 2 - 0.21])
    if on_wall:
        # Depth of the turned body's lowest point below its centre (world z).
        if normals is None:
            low = offsets
        else:
            corners = np.array(_core.ConvexBlock.from_planes(normals, offsets).vertices)
            low = -float(rotate(turn[0], corners)[:, 2].min())
        centre[2] = low + 0.25
    cpl.set_states(centre[None], turn, ZERO, ZERO)
    archimedes = -volume * g  # rho = 1
    scale = float(np.linalg.norm(archimedes))
    chunk = acoustic_chunk(L, 200)
    # (a component that is zero at rest would never settle relatively: the force along
    # Archimedes' and the force's distance from it, both relative to |F_A|)
    run = run_to_steady(cpl, lambda: (cpl.forces[0] @ archimedes / scale ** 2,
                                      1.0 + np.linalg.norm(cpl.forces[0] - archimedes) / scale),
                        chunk, rel_tol, max_steps)
    force, torque = cpl.forces[0], cpl.torques[0]
    return {"case": "hydrostatic_force", "shape": shape, "size": size, "tau": tau, "collision": collision,
            "hydrostatics": hydrostatics, "weighting": weighting, "solid_operator": solid_operator,
            "on_wall": on_wall, "cells": L, "gravity": g.tolist(),
            "force": force.tolist(), "archimedes": archimedes.tolist(),
            "error": float(np.linalg.norm(force - archimedes) / scale),
            "ratio": float(force @ archimedes / scale ** 2),
            "hydrostatic_part": float(cpl.hydrostatic_forces[0] @ archimedes / scale ** 2),
            "torque": float(np.linalg.norm(torque) / (scale * size)),
            "covered_volume": cpl.covered_volume(0) / volume,
            "steps": run["steps"], "seconds": run["seconds"], "converged": run["converged"]}


def fixed_block_force(resolution, reynolds=5.0, tau=0.7, collision="mrt", subsamples=4,
                      length=(2.0, 3.0), half_width=1.75, chunk=None, rel_tol=1e-3, max_steps=60000,
                      start=None, keep_fields=False, weighting="holdych", solid_operator="bounce_back"):
    """Force on an irregular hexahedron of volume a^3 (``irregular_hexahedron``, a =
    ``resolution`` cells) held at the centre of a square duct with free-slip walls
    (side 2 half_width a), velocity inlet U ``length[0]`` a upstream, pressure outlet
    ``length[1]`` a downstream; Re = U a / nu. Diffusive scaling at fixed tau, so
    refining changes only the resolution: U = Re nu / a. Returns the drag and lift
    coefficients F / (1/2 rho U^2 a^2) (x, y, z).

    The flow starts uniform, or from ``start`` = (velocity / U, density) fields of
    another resolution (``keep_fields=True`` returns them under 'fields'), resampled
    to this grid: the steady state does not depend on the start, only the time to
    reach it (``fixed_block_series``)."""
    a = float(resolution)
    nu = _nu(tau)
    U = reynolds * nu / a
    nx = int(round((length[0] + length[1]) * a))
    ny = nz = int(round(2 * half_width * a))
    # max_mach 0.15: the impulsive start's pressure wave briefly lifts cells near the body
    # past Mach 0.1 (0.1004 seen at U = 0.05, Mach 0.087) before the flow settles below it.
    f = Fluid((nx, ny, nz), dx=1.0, nu=nu, rho=1.0, dt=1.0, collision=collision, solid_weighting=weighting, solid_operator=solid_operator,
              max_mach=0.15,
              boundaries={"x-": ("velocity_inlet", (U, 0.0, 0.0)), "x+": ("pressure_outlet", 0.0),
                          "y-": "free_slip", "y+": "free_slip", "z-": "free_slip", "z+": "free_slip"})
    _start(f, (U, 0.0, 0.0), start)
    normals, offsets = irregular_hexahedron()
    cpl = f.couple(subsamples=subsamples)
    cpl.add_polyhedron(normals, offsets * a)
    _states(cpl, (length[0] * a, half_width * a, half_width * a))
    dynamic = 0.5 * U * U * a * a
    if chunk is None:
        chunk = acoustic_chunk(nx, 2 * a / U)
    run = run_to_steady(cpl, lambda: cpl.forces[0, 0] / dynamic, chunk, rel_tol, max_steps)
    coeff = cpl.forces[0] / dynamic
    cells = nx * ny * nz
    fields = {"fields": (f.velocity() / U, f.density())} if keep_fields else {}
    return {**fields, "case": "fixed_block_force", "resolution": int(resolution), "reynolds": reynolds, "tau": tau,
            "u_lattice": U, "collision": collision, "weighting": weighting, "domain": [nx, ny, nz],
            "cd": float(coeff[0]), "cy": float(coeff[1]), "cz": float(coeff[2]),
            "covered_volume": cpl.covered_volume(0) / a ** 3,
            "steps": run["steps"], "seconds": run["seconds"], "cells": cells,
            "cell_updates": cells * run["steps"], "chunk": chunk,
            "converged": run["converged"], "drift": run["drift"], "tail": run["tail"]}


def momentum_exchange(steps=60, tau=0.8, **fluid_kwargs):
    """Periodic box (24 x 20 x 22), no gravity: a sphere (R 3.5) and a turned
    block, moving and spinning, exchange momentum with the fluid; the bodies
    are integrated with the returned force (v += F dt / m per fluid step).
    Returns the momentum the bodies gave the fluid and the drift of fluid +
    bodies, both relative to the largest component of the start's momentum."""
    fluid = Fluid((24, 20, 22), dx=1.0, nu=_nu(tau), rho=1.0, dt=1.0, **fluid_kwargs)
    c = fluid.couple()
    c.add_sphere(3.5)
    c.add_polyhedron(np.vstack([np.eye(3), -np.eye(3)]), [3.0, 3.0, 2.5, 2.5, 2.0, 2.0])
    mass = np.array([2.0 * 4 / 3 * math.pi * 3.5 ** 3, 1.5 * 6 * 5 * 4])
    x = np.array([[6.0, 10.0, 11.0], [17.0, 9.0, 12.0]])
    q = np.vstack([[1.0, 0.0, 0.0, 0.0], rotation_quaternion((1, 1, 0), 0.5)])
    v0 = np.array([[0.02, 0.01, -0.005], [-0.01, 0.0, 0.015]])
    v, w = v0.copy(), np.array([[0.0, 0.0, 0.004], [0.003, -0.002, 0.0]])
    start = fluid.momentum() + mass @ v
    for _ in range(steps):
        c.set_states(x, q, v, w)
        c.advance(1)
        v = v + c.forces / mass[:, None]
        x = x + v
    scale = np.abs(start).max()
    return {"exchanged": float(np.abs(mass[:, None] * (v - v0)).max() / scale),
            "drift": float(np.abs(fluid.momentum() + mass @ v - start).max() / scale)}


def observed_order(values, resolutions):
    """Richardson: from three solutions at resolutions n1 < n2 < n3 (any ratios), the
    order p with (v1 - v2) / (v2 - v3) = (n1^-p - n2^-p) / (n2^-p - n3^-p), solved by
    bisection on p in (0.05, 8), and the extrapolated value v3 + (v3 - v2) / ((n3/n2)^p - 1).
    Returns (p, extrapolated) or (None, None) when the differences do not shrink monotonically."""
    v1, v2, v3 = values
    n1, n2, n3 = resolutions
    d12, d23 = v1 - v2, v2 - v3
    if d23 == 0 or d12 / d23 <= 0:
        return None, None
    target = d12 / d23

    def ratio(p):
        return (n1 ** -p - n2 ** -p) / (n2 ** -p - n3 ** -p)

    lo, hi = 0.05, 8.0
    if not (ratio(lo) - target) * (ratio(hi) - target) < 0:
        return None, None
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if (ratio(lo) - target) * (ratio(mid) - target) <= 0:
            hi = mid
        else:
            lo = mid
    p = 0.5 * (lo + hi)
    return p, v3 + (v3 - v2) / ((n3 / n2) ** p - 1)


def _resample(field, shape):
    """Trilinear resampling of a cell-centred field (..., nz, ny, nx) onto ``shape``
    cells covering the same box."""
    field = np.asarray(field, float)
    out = field
    for axis, n in zip(range(field.ndim - 3, field.ndim), shape):
        m = out.shape[axis]
        x = (np.arange(n) + 0.5) * m / n - 0.5  # new cell centres in old cell index units
        x = np.clip(x, 0.0, m - 1.0)
        i0 = np.minimum(np.floor(x).astype(int), max(m - 2, 0))
        w = (x - i0)
        i1 = np.minimum(i0 + 1, m - 1)
        a = np.take(out, i0, axis=axis)
        b = np.take(out, i1, axis=axis)
        shape_w = [1] * out.ndim
        shape_w[axis] = n
        w = w.reshape(shape_w)
        out = a * (1 - w) + b * w
    return out


def resolution_series(case, resolutions, value="cd", warm_start=False, **kwargs):
    """``case(n, start=..., keep_fields=..., **kwargs)`` at increasing resolutions n,
    each (with warm_start) starting from the previous one's steady fields; returns
    (results, observed order, Richardson-extrapolated ``value``) from the last three."""
    results, start = [], None
    for n in sorted(resolutions):
        r = case(n, start=start, keep_fields=warm_start, **kwargs)
        start = r.pop("fields", None)
        r["resolution"] = n
        r["warm_start"] = bool(results) and warm_start
        results.append(r)
    last = results[-3:]
    order, extrapolated = (observed_order([r[value] for r in last], [r["resolution"] for r in last])
                           if len(results) >= 3 else (None, None))
    return results, order, extrapolated


def fixed_block_series(resolutions, warm_start=False, **kwargs):
    """fixed_block_force at increasing resolutions a (resolution_series)."""
    return resolution_series(fixed_block_force, resolutions, warm_start=warm_start, **kwargs)


def sphere_drag_series(re, diameters, warm_start=True, **kwargs):
    """sphere_drag at increasing diameters D in cells, in the same duct (in units of
    D), each from the previous one's steady flow (resolution_series): (results,
    observed order, Richardson-extrapolated Cd)."""
    return resolution_series(lambda d, **kw: sphere_drag(re, diameter=d, **kw), diameters,
                             warm_start=warm_start, **kwargs)
