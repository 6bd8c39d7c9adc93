#pragma once
// ParaView output of regular-grid point data through the VTK library: one
// .vti file (vtkXMLImageDataWriter, binary, zlib) per written step plus a
// .pvd collection that indexes them by physical time. Nothing is written
// unless write() is called.
#include <array>
#include <string>
#include <vector>

namespace rockscour {

struct GridField {
  std::string name;
  int components = 1;        // 1 (scalar) or 3 (vector)
  std::vector<double> data;  // component-major: data[c * points + i], x fastest
};

class VtkImageSeries {
 public:
  // Files go to directory/basename_<step>.vti and directory/basename.pvd.
  VtkImageSeries(std::string directory, std::string basename);
  void write(long long step, double time, std::array<int, 3> points,
             std::array<double, 3> origin, double spacing, const std::vector<GridField>& fields);
  const std::string& pvdPath() const { return pvdPath_; }
  const std::vector<std::string>& files() const { return files_; }

 private:
  void writeCollection() const;
  std::string directory_, basename_, pvdPath_;
  std::vector<std::string> files_;
  std::vector<double> times_;
};

}  // namespace rockscour
