#pragma once
// The engine's image files from VTK: CTs (NRRD, MetaImage, NIfTI, a DICOM series folder,
// through ITK, LPS geometry kept exactly, direction matrix included) and 2D images (PNG,
// TIFF, MetaImage). The same readers as the command line's, so a Python result and a
// command-line result start from identical voxels.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

class vtkImageData;

class VTKMTFN_EXPORT vtkMTFNImageIO : public vtkMTFNObject {
public:
  static vtkMTFNImageIO* New();
  vtkTypeMacro(vtkMTFNImageIO, vtkMTFNObject);

  /// A CT (or any volume) as float voxels with Origin, Spacing and DirectionMatrix (LPS, mm).
  bool ReadVolume(const char* path, vtkImageData* out);
  /// Write a volume (format by extension), its DirectionMatrix included; as 16-bit
  /// integers when `int16` (values must then be integral and in range), else float.
  bool WriteVolume(vtkImageData* volume, const char* path, bool int16);
  /// A single-channel 2D image as float, pixel (u, v) at index (u, v), row 0 first; spacing 1.
  bool ReadImage(const char* path, vtkImageData* out);
  /// Write a 2D image as float (.mha, .tif) .
  bool WriteImage(vtkImageData* image, const char* path);

protected:
  vtkMTFNImageIO() = default;
  ~vtkMTFNImageIO() override = default;

private:
  vtkMTFNImageIO(const vtkMTFNImageIO&) = delete;
  void operator=(const vtkMTFNImageIO&) = delete;
};
