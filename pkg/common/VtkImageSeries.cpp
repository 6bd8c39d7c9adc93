#include "pkg/common/VtkImageSeries.hpp"

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <vtkDoubleArray.h>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkXMLImageDataWriter.h>

namespace rockscour {

VtkImageSeries::VtkImageSeries(std::string directory, std::string basename)
    : directory_(std::move(directory)), basename_(std::move(basename)) {
  std::filesystem::create_directories(directory_);
  pvdPath_ = (std::filesystem::path(directory_) / (basename_ + ".pvd")).string();
}

void VtkImageSeries::write(long long step, double time, std::array<int, 3> points,
                           std::array<double, 3> origin, double spacing,
                           const std::vector<GridField>& fields) {
  const long long n = (long long)points[0] * points[1] * points[2];
  vtkNew<vtkImageData> image;
  image->SetDimensions(points[0], points[1], points[2]);
  image->SetOrigin(origin[0], origin[1], origin[2]);
  image->SetSpacing(spacing, spacing, spacing);
  for (const GridField& field : fields) {
    if ((long long)field.data.size() != field.components * n)
      throw std::invalid_argument("field " + field.name + " has the wrong size for the grid");
    vtkNew<vtkDoubleArray> array;
    array->SetName(field.name.c_str());
    array->SetNumberOfComponents(field.components);
    array->SetNumberOfTuples(n);
    for (long long i = 0; i < n; ++i)
      for (int c = 0; c < field.components; ++c)
        array->SetComponent(i, c, field.data[c * n + i]);
    image->GetPointData()->AddArray(array);
  }
  const std::string name = basename_ + "_" + std::to_string(step) + ".vti";
  const std::string path = (std::filesystem::path(directory_) / name).string();
  vtkNew<vtkXMLImageDataWriter> writer;
  writer->SetFileName(path.c_str());
  writer->SetInputData(image);
  writer->SetDataModeToAppended();
  writer->SetCompressorTypeToZLib();
  if (writer->Write() != 1) throw std::runtime_error("VTK could not write " + path);
  files_.push_back(name);
  times_.push_back(time);
  writeCollection();
}

void VtkImageSeries::writeCollection() const {
  std::ofstream out(pvdPath_);
  if (!out) throw std::runtime_error("cannot write " + pvdPath_);
  out << "<?xml version=\"1.0\"?>\n"
         "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
         "  <Collection>\n";
  out.precision(17);
  for (std::size_t i = 0; i < files_.size(); ++i)
    out << "    <DataSet timestep=\"" << times_[i] << "\" group=\"\" part=\"0\" file=\""
        << files_[i] << "\"/>\n";
  out << "  </Collection>\n</VTKFile>\n";
}

}  // namespace rockscour
