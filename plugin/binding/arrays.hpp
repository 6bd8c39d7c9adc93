#pragma once
// numpy <-> Eigen conversions shared by the bindings.
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <pybind11/numpy.h>

namespace rockscour::binding {

using Points = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

inline std::vector<Eigen::Vector3d> toPoints(const Points& a, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != 3)
    throw std::invalid_argument(std::string(what) + " must be an array of shape (n, 3)");
  std::vector<Eigen::Vector3d> out(a.shape(0));
  for (pybind11::ssize_t i = 0; i < a.shape(0); ++i) out[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2)};
  return out;
}

// Quaternions (w, x, y, z), one per row, as given (the cores normalise them);
// rows >= 0: the number of rows required.
inline std::vector<Eigen::Quaterniond> toQuaternions(const Points& a, const char* what, long long rows = -1) {
  if (a.ndim() != 2 || a.shape(1) != 4 || (rows >= 0 && a.shape(0) != rows))
    throw std::invalid_argument(std::string(what) + " must be an array of shape (" +
                                (rows >= 0 ? std::to_string(rows) : std::string("n")) + ", 4): quaternions (w, x, y, z)");
  std::vector<Eigen::Quaterniond> out(a.shape(0));
  for (pybind11::ssize_t i = 0; i < a.shape(0); ++i) out[i] = {a.at(i, 0), a.at(i, 1), a.at(i, 2), a.at(i, 3)};
  return out;
}

inline pybind11::array_t<double> toArray(const std::vector<Eigen::Vector3d>& v) {
  pybind11::array_t<double> out({pybind11::ssize_t(v.size()), pybind11::ssize_t(3)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < v.size(); ++i)
    for (int a = 0; a < 3; ++a) w(i, a) = v[i][a];
  return out;
}

}  // namespace rockscour::binding
