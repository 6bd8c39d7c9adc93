#pragma once
#include <pybind11/pybind11.h>

namespace rockscour::binding {
int& liveKokkosObjects();
void bindLbm(pybind11::module_& m);
void bindDem(pybind11::module_& m);
}  // namespace rockscour::binding
