#pragma once
// Everything a BlockSystem carries from one step to the next, as named flat
// arrays (checkpoints): block states with the integrator's forces, masses,
// materials and settings, every candidate pair's contact history (shear
// spring, bond, the LP basis and analytic-centre warm starts), broken bonds
// and the collider's last build. Restored into a system built the same way
// (same shapes and blocks in the same order), a run goes on bitwise as if it
// had never stopped. Shapes are not state: they are compared, not restored.
#include <map>
#include <string>
#include <vector>

namespace rockscour::dem {

struct BlockSystemState {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<long long>> integers;
};

}  // namespace rockscour::dem
