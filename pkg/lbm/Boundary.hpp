#pragma once
// Boundary conditions of the box faces and of solid cells, applied while
// populations are pulled (StreamCollideKernel.hpp). All in lattice units.
#include <cstdint>

#include <Kokkos_Core.hpp>

namespace rockscour::lbm {

enum class FaceType : int {
  Periodic = 0,        // wraps to the opposite face (both faces of an axis must be periodic)
  NoSlip = 1,          // half-way bounce-back, wall at rest
  MovingWall = 2,      // half-way bounce-back with wall velocity (Ladd 1994)
  VelocityInlet = 3,   // bounce-back with the prescribed inflow velocity
  PressureOutlet = 4,  // anti-bounce-back with the prescribed density (pressure)
  FreeSlip = 5,        // specular reflection: zero normal velocity, zero shear stress
};

// Faces are numbered 2*axis + side: 0 = x-, 1 = x+, 2 = y-, 3 = y+, 4 = z-, 5 = z+.
constexpr int numFaces = 6;

template <class Real>
struct FaceRule {
  FaceType type = FaceType::Periodic;
  Real velocity[3] = {0, 0, 0};  // wall / inflow velocity [lattice]
  Real density = 1;              // outlet density [lattice]
};

template <class Real>
struct BoxBoundaries {
  FaceRule<Real> face[numFaces];
  KOKKOS_INLINE_FUNCTION bool periodic(int axis) const {
    return face[2 * axis].type == FaceType::Periodic;
  }
};

// Per-cell classification stored only when a scene has walls or solid cells.
enum CellKind : std::uint8_t {
  FluidInterior = 0,  // every neighbour is a fluid cell reached through periodic wrap at most
  FluidBoundary = 1,  // some neighbour is a solid cell or lies beyond a non-periodic face
  SolidCell = 2,      // fixed obstacle: no-slip bounce-back for its fluid neighbours
};

}  // namespace rockscour::lbm
