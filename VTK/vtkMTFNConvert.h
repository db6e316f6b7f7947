#pragma once
// Conversions between the VTK types of the vtkMTFN classes and the engine's plain values
// (private, not wrapped). Everything is copied: the engine keeps no pointer into VTK data.
// Checks throw mtfn::InputError naming `what`, for guard() to report.
#include "Geometry/CArmCamera.h"
#include "Volume/Volume.h"

#include <opencv2/core.hpp>

#include <vector>

class vtkImageData;
class vtkMatrix4x4;
class vtkPoints;
class vtkMTFNCArmCamera;

namespace mtfnvtk {

/// A 4x4 matrix; InputError for a null matrix or a non-finite element.
mtfn::Mat4 toMat4(vtkMatrix4x4* m, const char* what);
void fromMat4(const mtfn::Mat4& T, vtkMatrix4x4* out);
/// A 3x4 projection matrix into rows 0-2; row 3 set to (0, 0, 0, 1) only to keep the 4x4
/// well formed (it is not part of P).
void fromMat34(const mtfn::Mat34& P, vtkMatrix4x4* out);

/// A CT as the engine's volume: scalars (component 0, any numeric type) as float, voxel
/// centres at Origin + DirectionMatrix * diag(Spacing) * index (VTK 9.1's vtkImageData
/// geometry, the same as ITK's), or, when ijkToLps is given, at ijkToLps * (i, j, k, 1) with
/// index (0, 0, 0) the first voxel of the extent (how Slicer holds a volume: an image with
/// unit geometry and an IJK-to-RAS matrix beside it). InputError for a missing image, no
/// scalars, or a geometry the engine refuses (volumeProblem).
mtfn::VolumeF toVolume(vtkImageData* image, vtkMatrix4x4* ijkToLps, const char* what);
/// The volume's voxels and its LPS geometry (origin, spacing, direction matrix).
void fromVolume(const mtfn::VolumeF& volume, vtkImageData* out);

/// A 2D image (one slice, scalars component 0) as CV_32F, row v = the image's j index.
cv::Mat toImage(vtkImageData* image, const char* what);
/// A single-channel image (converted to float) as a W x H x 1 float image; spacing
/// (su, sv, 1), origin 0.
void fromImage(const cv::Mat& image, double su, double sv, vtkImageData* out);

std::vector<mtfn::Vec3> toPoints(vtkPoints* points, const char* what);
void fromPoints(const std::vector<mtfn::Vec3>& points, vtkPoints* out);

/// The engine's camera; InputError for a missing camera or one the engine refuses.
mtfn::CArmCamera toCamera(vtkMTFNCArmCamera* camera, const char* what);
void fromCamera(const mtfn::CArmCamera& camera, vtkMTFNCArmCamera* out);

} // namespace mtfnvtk
