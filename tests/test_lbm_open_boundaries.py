"""Velocity inlet and pressure outlet: a uniform inflow into a plane channel
develops into Poiseuille flow. Checked against the analytic solution of the
developed region: parabolic profile, flux equal to the inflow, and the
pressure gradient dp/dx = -12 rho nu U/H^2."""
import numpy as np

from rockscour import _core

FACE = {"x-": 0, "x+": 1, "z-": 4, "z+": 5}


def developed_channel(collision, height=16, length=96, u_in=0.02, tau=0.8, steps=12000):
    s = _core.FluidSettings()
    s.shape = [length, 1, height]
    s.tau = tau
    s.collision = getattr(_core.CollisionModel, collision)
    s.set_face(FACE["x-"], _core.FaceRule(_core.FaceType.velocity_inlet, (u_in, 0.0, 0.0)))
    s.set_face(FACE["x+"], _core.FaceRule(_core.FaceType.pressure_outlet, (0.0, 0.0, 0.0), 1.0))
    s.set_face(FACE["z-"], _core.FaceRule(_core.FaceType.no_slip))
    s.set_face(FACE["z+"], _core.FaceRule(_core.FaceType.no_slip))
    lattice = _core.FluidLattice(s)
    lattice.step(steps)
    return lattice


def test_inlet_outlet_channel_develops_poiseuille_flow():
    height, length, u_in, tau = 16, 96, 0.02, 0.8
    nu = (tau - 0.5) / 3
    for collision in ("mrt", "bgk"):
        lattice = developed_channel(collision, height, length, u_in, tau)
        u = lattice.velocity()[0, :, 0, :]          # (z, x)
        rho = lattice.density()[:, 0, :]
        assert np.all(np.isfinite(u))
        z = np.arange(height) + 0.5
        middle = slice(3 * height, length - 2 * height)  # developed, away from both ends
        flux = u[:, middle].sum(axis=0) / height    # mean velocity at each x
        mass_flux = (rho * u)[:, middle].sum(axis=0)  # steady: the same at every x
        profile = u[:, middle].mean(axis=1)
        parabola = 6 * u_in * z * (height - z) / height ** 2
        profile_error = np.sqrt(np.sum((profile - parabola) ** 2) / np.sum(parabola ** 2))
        pressure = rho[:, middle].mean(axis=0) / 3  # p = cs^2 rho
        x = np.arange(length)[middle] + 0.5
        gradient = np.polyfit(x, pressure, 1)[0]
        expected_gradient = -12 * nu * u_in / height ** 2  # rho ~ 1
        print(f"{collision}: mean velocity/U_in {flux.mean() / u_in:.5f}, "
              f"mass-flux spread {np.ptp(mass_flux) / mass_flux.mean():.1e}, "
              f"profile L2 error {profile_error:.2e}, dp/dx {gradient:.4e} vs {expected_gradient:.4e}")
        assert abs(flux.mean() / u_in - 1) < 0.01
        assert np.ptp(mass_flux) / mass_flux.mean() < 1e-3
        assert profile_error < 0.01
        assert abs(gradient / expected_gradient - 1) < 0.03
        # The outlet holds its density: the last cell's pressure is near p_out = 1/3.
        assert abs(rho[:, -1].mean() - 1) < abs(rho[:, 0].mean() - 1)
