"""Analytic-solution flows for the D3Q27 fluid, in lattice units.

Every case uses diffusive scaling at fixed tau (dt ~ dx^2, lattice velocity
~ dx), so both the lattice and the compressibility errors fall as dx^2 and
the observed order of convergence is 2 for a second-order scheme. Each
function returns a dict with the relative L2 velocity error, the number of
cells along the resolved axis, steps, and the wall time of the time loop.
"""
import math
import time

import numpy as np

from .. import _core

FACE = {"x-": 0, "x+": 1, "y-": 2, "y+": 3, "z-": 4, "z+": 5}


def _settings(shape, collision, tau, gravity=(0.0, 0.0, 0.0), les=False):
    s = _core.FluidSettings()
    s.shape = list(shape)
    s.collision = getattr(_core.CollisionModel, collision)
    s.tau = tau
    s.gravity = list(gravity)
    s.les = les
    return s


def _rel_l2(u, exact):
    return float(np.sqrt(np.sum((u - exact) ** 2) / np.sum(exact ** 2)))


def _timed_steps(lattice, steps):
    t0 = time.perf_counter()
    lattice.step(steps)
    return time.perf_counter() - t0


def _sine_series(z, height, t, nu, coeff, odd_only):
    """sum_n coeff(n) sin(n pi z/height) exp(-n^2 pi^2 nu t / height^2)."""
    total = np.zeros_like(z)
    for n in range(1, 400):
        if odd_only and n % 2 == 0:
            continue
        decay = math.exp(-(n * math.pi) ** 2 * nu * t / height ** 2)
        if decay < 1e-18:
            break
        total += coeff(n) * np.sin(n * math.pi * z / height) * decay
    return total


def couette_startup(n, collision="mrt", tau=0.8, fourier=0.1):
    """Impulsively started plane Couette flow: wall z = 0 at rest, wall z = n
    moving at U along x; profile at nu t/H^2 = fourier against the series
    u = U z/H + sum 2U(-1)^k/(k pi) sin(k pi z/H) exp(-k^2 pi^2 nu t/H^2)."""
    nu = (tau - 0.5) / 3.0
    wall_speed = 0.4 / n
    s = _settings((1, 1, n), collision, tau)
    s.set_face(FACE["z-"], _core.FaceRule(_core.FaceType.no_slip))
    s.set_face(FACE["z+"], _core.FaceRule(_core.FaceType.moving_wall, (wall_speed, 0.0, 0.0)))
    lattice = _core.FluidLattice(s)
    steps = int(round(fourier * n * n / nu))
    wall = _timed_steps(lattice, steps)
    z = np.arange(n) + 0.5
    exact = wall_speed * z / n + _sine_series(
        z, n, steps, nu, lambda k: 2 * wall_speed * (-1) ** k / (k * math.pi), False)
    u = lattice.velocity()[0, :, 0, 0]
    return {"case": "couette", "collision": collision, "n": n, "steps": steps,
            "error": _rel_l2(u, exact), "wall_time": wall, "cells": n}


def _gravity_film_scene(n, collision, tau, fourier, angle_deg, top):
    """Flow driven by gravity g(sin a, 0, -cos a) between a no-slip bottom at
    z = 0 and a top at z = n that is no-slip (plane Poiseuille, a = 90 deg)
    or free-slip (film down a plane inclined at a): the settings, the steps
    and the exact u_x(z) after them."""
    nu = (tau - 0.5) / 3.0
    u_max = 0.2 / n
    depth = n if top == "free_slip" else n / 2.0      # distance wall -> max velocity
    g_along = 2.0 * nu * u_max / depth ** 2
    a = math.radians(angle_deg)
    g = (g_along, 0.0, -g_along * math.cos(a) / math.sin(a)) if angle_deg != 90 else (g_along, 0.0, 0.0)
    s = _settings((1, 1, n), collision, tau, gravity=g)
    s.set_face(FACE["z-"], _core.FaceRule(_core.FaceType.no_slip))
    s.set_face(FACE["z+"], _core.FaceRule(getattr(_core.FaceType, top)))
    width = n if top == "no_slip" else 2 * n          # equivalent symmetric channel
    steps = int(round(fourier * width * width / nu))
    z = np.arange(n) + 0.5
    steady = g_along / (2 * nu) * z * (width - z)
    exact = steady - _sine_series(
        z, width, steps, nu, lambda k: 4 * g_along * width ** 2 / (nu * (k * math.pi) ** 3), True)
    return s, steps, exact


def _gravity_film(n, collision, tau, fourier, angle_deg, top):
    s, steps, exact = _gravity_film_scene(n, collision, tau, fourier, angle_deg, top)
    lattice = _core.FluidLattice(s)
    wall = _timed_steps(lattice, steps)
    u = lattice.velocity()[0, :, 0, 0]
    return lattice, u, exact, steps, wall


def poiseuille_scene(n, collision="mrt", tau=0.8, fourier=0.1):
    """poiseuille_startup's settings, steps and exact profile, for a run elsewhere
    (the GPU check): its error is film_error(velocity (3, nz, ny, nx), exact)."""
    return _gravity_film_scene(n, collision, tau, fourier, 90, "no_slip")


def film_error(velocity, exact):
    return _rel_l2(np.asarray(velocity)[0, :, 0, 0], exact)


def poiseuille_startup(n, collision="mrt", tau=0.8, fourier=0.1):
    """Gravity-driven plane Poiseuille flow started from rest (series solution)."""
    lattice, _, exact, steps, wall = _gravity_film(n, collision, tau, fourier, 90, "no_slip")
    return {"case": "poiseuille", "collision": collision, "n": n, "steps": steps,
            "error": film_error(lattice.velocity(), exact), "wall_time": wall, "cells": n}


def inclined_film(n, collision="mrt", tau=0.8, fourier=0.1, angle_deg=30.0):
    """Water film down a plane inclined at angle_deg, free-slip surface,
    started from rest: half of a Poiseuille channel of width 2H."""
    _, u, exact, steps, wall = _gravity_film(n, collision, tau, fourier, angle_deg, "free_slip")
    return {"case": "inclined_film", "collision": collision, "n": n, "steps": steps,
            "error": _rel_l2(u, exact), "wall_time": wall, "cells": n}


def taylor_green_fields(n, amplitude):
    k = 2 * math.pi / n
    x = (np.arange(n) + 0.5) * k
    Z, Y, X = np.meshgrid(x, x, x, indexing="ij")
    u = np.zeros((3, n, n, n))
    u[0] = amplitude * np.sin(X) * np.cos(Y) * np.cos(Z)
    u[1] = -amplitude * np.cos(X) * np.sin(Y) * np.cos(Z)
    return u


def taylor_green(n, collision="mrt", tau=0.8, decay=0.5, reynolds=1e-3, les=False):
    """3-D Taylor-Green vortex u = U(sin x cos y cos z, -cos x sin y cos z, 0) in
    a periodic box at low Reynolds number Re = U/(nu k): it decays as
    exp(-3 nu k^2 t); the nonlinear correction is O(Re), far below the
    lattice error. Compared at 3 nu k^2 t = decay."""
    nu = (tau - 0.5) / 3.0
    k = 2 * math.pi / n
    amplitude = reynolds * nu * k
    lattice = _core.FluidLattice(_settings((n, n, n), collision, tau, les=les))
    u0 = taylor_green_fields(n, amplitude)
    lattice.initialise(np.ones((n, n, n)), u0)
    steps = int(round(decay / (3 * nu * k * k)))
    wall = _timed_steps(lattice, steps)
    exact = u0 * math.exp(-3 * nu * k * k * steps)
    return {"case": "taylor_green", "collision": collision, "n": n, "steps": steps,
            "error": _rel_l2(lattice.velocity(), exact), "wall_time": wall, "cells": n ** 3}


CASES = {
    "couette": couette_startup,
    "poiseuille": poiseuille_startup,
    "inclined_film": inclined_film,
    "taylor_green": taylor_green,
}


def observed_order(results):
    """Least-squares slope of -log(error) against log(n)."""
    n = np.log([r["n"] for r in results])
    e = np.log([r["error"] for r in results])
    return float(-np.polyfit(n, e, 1)[0])
