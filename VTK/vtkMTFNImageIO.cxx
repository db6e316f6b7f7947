#include "vtkMTFNImageIO.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "IO/ImageIO.h"
#include "IO/VolumeIO.h"

#include <vtkImageData.h>
#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNImageIO);

namespace {
void need(const char* path, const void* data, const char* method) {
  if (!path || !*path) throw mtfn::InputError(std::string(method) + ": no path given");
  if (!data) throw mtfn::InputError(std::string(method) + ": no image given");
}
} // namespace

bool vtkMTFNImageIO::ReadVolume(const char* path, vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    need(path, out, "ReadVolume");
    mtfnvtk::fromVolume(mtfn::readVolume(path), out);
  });
}

bool vtkMTFNImageIO::WriteVolume(vtkImageData* volume, const char* path, bool int16) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    need(path, volume, "WriteVolume");
    mtfn::writeVolume(mtfnvtk::toVolume(volume, nullptr, "WriteVolume"), path,
                      int16 ? mtfn::VoxelType::Int16 : mtfn::VoxelType::Float32);
  });
}

bool vtkMTFNImageIO::ReadImage(const char* path, vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    need(path, out, "ReadImage");
    mtfnvtk::fromImage(mtfn::readImage(path), 1, 1, out);
  });
}

bool vtkMTFNImageIO::WriteImage(vtkImageData* image, const char* path) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    need(path, image, "WriteImage");
    mtfn::writeImage(mtfnvtk::toImage(image, "WriteImage"), path, mtfn::ImageDepth::Float32);
  });
}
