#include "vtkMTFNConvert.h"

#include "vtkMTFNCArmCamera.h"

#include "Core/Error.h"

#include <vtkDataArray.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkMatrix3x3.h>
#include <vtkMatrix4x4.h>
#include <vtkPointData.h>
#include <vtkPoints.h>

#include <cmath>
#include <string>

namespace mtfnvtk {

using mtfn::InputError;

mtfn::Mat4 toMat4(vtkMatrix4x4* m, const char* what) {
  if (!m) throw InputError(std::string(what) + ": no matrix given");
  mtfn::Mat4 T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) {
      T(r, c) = m->GetElement(r, c);
      if (!std::isfinite(T(r, c))) throw InputError(std::string(what) + ": the matrix has a non-finite element");
    }
  return T;
}

void fromMat4(const mtfn::Mat4& T, vtkMatrix4x4* out) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out->SetElement(r, c, T(r, c));
}

void fromMat34(const mtfn::Mat34& P, vtkMatrix4x4* out) {
  out->Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) out->SetElement(r, c, P(r, c));
}

namespace {

vtkDataArray* scalarsOf(vtkImageData* image, const char* what) {
  if (!image) throw InputError(std::string(what) + ": no image given");
  vtkDataArray* s = image->GetPointData() ? image->GetPointData()->GetScalars() : nullptr;
  if (!s) throw InputError(std::string(what) + ": the image has no scalars");
  if (s->GetNumberOfTuples() != image->GetNumberOfPoints())
    throw InputError(std::string(what) + ": the image's scalars do not match its dimensions");
  return s;
}

// Component 0 of every tuple as float. GetComponent is a virtual call per voxel, but it
// handles every scalar type and layout and costs ~0.1 s on a 26 M voxel CT, against the
// several seconds the attenuation volume and the DRR take.
void copyComponent0(vtkDataArray* s, float* out) {
  const vtkIdType n = s->GetNumberOfTuples();
  if (auto* f = vtkFloatArray::SafeDownCast(s); f && f->GetNumberOfComponents() == 1) {
    const float* p = f->GetPointer(0);
    std::copy(p, p + n, out);
    return;
  }
  for (vtkIdType i = 0; i < n; ++i) out[i] = static_cast<float>(s->GetComponent(i, 0));
}

} // namespace

mtfn::VolumeF toVolume(vtkImageData* image, vtkMatrix4x4* ijkToLps, const char* what) {
  vtkDataArray* s = scalarsOf(image, what);
  int ext[6];
  image->GetExtent(ext);
  mtfn::VolumeF v;
  v.size = {ext[1] - ext[0] + 1, ext[3] - ext[2] + 1, ext[5] - ext[4] + 1};
  if (v.size[0] <= 0 || v.size[1] <= 0 || v.size[2] <= 0) throw InputError(std::string(what) + ": the image is empty");
  if (ijkToLps) {
    const mtfn::Mat4 A = toMat4(ijkToLps, what);
    if (A(3, 0) != 0 || A(3, 1) != 0 || A(3, 2) != 0 || A(3, 3) != 1)
      throw InputError(std::string(what) + ": the IJK-to-LPS matrix's last row must be (0, 0, 0, 1)");
    for (int c = 0; c < 3; ++c) {
      v.spacing[c] = A.block<3, 1>(0, c).norm();
      if (!(v.spacing[c] > 0)) throw InputError(std::string(what) + ": the IJK-to-LPS matrix has a zero column");
      v.direction.col(c) = A.block<3, 1>(0, c) / v.spacing[c];
    }
    v.origin = A.block<3, 1>(0, 3);
  } else {
    double o[3], sp[3];
    image->GetOrigin(o);
    image->GetSpacing(sp);
    vtkMatrix3x3* d = image->GetDirectionMatrix();
    for (int r = 0; r < 3; ++r) {
      v.spacing[r] = sp[r];
      for (int c = 0; c < 3; ++c) v.direction(r, c) = d ? d->GetElement(r, c) : (r == c ? 1.0 : 0.0);
    }
    // VTK's index runs over the extent; the engine's starts at the extent's first voxel.
    const mtfn::Vec3 first(ext[0], ext[2], ext[4]);
    v.origin = mtfn::Vec3(o[0], o[1], o[2]) + v.direction * v.spacing.cwiseProduct(first);
  }
  v.voxels.resize(v.voxelCount());
  if (const std::string p = mtfn::volumeProblem(v); !p.empty()) throw InputError(std::string(what) + ": " + p);
  copyComponent0(s, v.voxels.data());
  return v;
}

void fromVolume(const mtfn::VolumeF& volume, vtkImageData* out) {
  out->Initialize();
  out->SetExtent(0, volume.size[0] - 1, 0, volume.size[1] - 1, 0, volume.size[2] - 1);
  out->SetOrigin(volume.origin.data());
  out->SetSpacing(volume.spacing.data());
  double d[9];
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) d[3 * r + c] = volume.direction(r, c);
  out->SetDirectionMatrix(d);
  vtkNew<vtkFloatArray> a;
  a->SetName("ImageScalars");
  a->SetNumberOfTuples(static_cast<vtkIdType>(volume.voxelCount()));
  std::copy(volume.voxels.begin(), volume.voxels.end(), a->GetPointer(0));
  out->GetPointData()->SetScalars(a);
}

cv::Mat toImage(vtkImageData* image, const char* what) {
  vtkDataArray* s = scalarsOf(image, what);
  int dims[3];
  image->GetDimensions(dims);
  if (dims[2] != 1)
    throw InputError(std::string(what) + ": a 2D image is needed (it has " + std::to_string(dims[2]) + " slices)");
  if (dims[0] <= 0 || dims[1] <= 0) throw InputError(std::string(what) + ": the image is empty");
  cv::Mat m(dims[1], dims[0], CV_32F);
  copyComponent0(s, m.ptr<float>(0));
  return m;
}

void fromImage(const cv::Mat& image, double su, double sv, vtkImageData* out) {
  cv::Mat f;
  image.convertTo(f, CV_32F);
  if (!f.isContinuous()) f = f.clone();
  out->Initialize();
  out->SetExtent(0, f.cols - 1, 0, f.rows - 1, 0, 0);
  out->SetOrigin(0, 0, 0);
  out->SetSpacing(su, sv, 1);
  vtkNew<vtkFloatArray> a;
  a->SetName("ImageScalars");
  a->SetNumberOfTuples(static_cast<vtkIdType>(f.total()));
  std::copy(f.ptr<float>(0), f.ptr<float>(0) + f.total(), a->GetPointer(0));
  out->GetPointData()->SetScalars(a);
}

std::vector<mtfn::Vec3> toPoints(vtkPoints* points, const char* what) {
  if (!points) throw InputError(std::string(what) + ": no points given");
  std::vector<mtfn::Vec3> p(static_cast<size_t>(points->GetNumberOfPoints()));
  for (vtkIdType i = 0; i < points->GetNumberOfPoints(); ++i) {
    points->GetPoint(i, p[i].data());
    if (!p[i].allFinite())
      throw InputError(std::string(what) + ": point " + std::to_string(i) + " has a non-finite coordinate");
  }
  return p;
}

void fromPoints(const std::vector<mtfn::Vec3>& points, vtkPoints* out) {
  out->SetDataTypeToDouble();
  out->SetNumberOfPoints(static_cast<vtkIdType>(points.size()));
  for (size_t i = 0; i < points.size(); ++i) out->SetPoint(static_cast<vtkIdType>(i), points[i].data());
}

mtfn::CArmCamera toCamera(vtkMTFNCArmCamera* camera, const char* what) {
  if (!camera) throw InputError(std::string(what) + ": no camera given");
  const int* size = camera->GetImageSize();
  const double* sp = camera->GetPixelSpacing();
  if (camera->GetPrincipalPointSet()) {
    const double* pp = camera->GetPrincipalPoint();
    return mtfn::CArmCamera(size[0], size[1], camera->GetSID(), mtfn::Vec2(sp[0], sp[1]), mtfn::Vec2(pp[0], pp[1]));
  }
  return mtfn::CArmCamera(size[0], size[1], camera->GetSID(), mtfn::Vec2(sp[0], sp[1]));
}

void fromCamera(const mtfn::CArmCamera& camera, vtkMTFNCArmCamera* out) {
  out->SetImageSize(camera.width(), camera.height());
  out->SetPixelSpacing(camera.pixelSpacing().x(), camera.pixelSpacing().y());
  out->SetSID(camera.sid());
  out->SetPrincipalPoint(camera.principalPoint().x(), camera.principalPoint().y());
}

} // namespace mtfnvtk
