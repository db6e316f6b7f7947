#include "vtkMTFNCArmCamera.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "IO/CaseIO.h"

#include <vtkMatrix3x3.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNCArmCamera);

void vtkMTFNCArmCamera::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "ImageSize: " << this->ImageSize[0] << " x " << this->ImageSize[1] << " px\n";
  os << indent << "PixelSpacing: " << this->PixelSpacing[0] << ", " << this->PixelSpacing[1] << " mm\n";
  os << indent << "SID: " << this->SID << " mm\n";
  os << indent << "PrincipalPoint: " << this->PrincipalPoint[0] << ", " << this->PrincipalPoint[1]
     << (this->PrincipalPointSet ? " px\n" : " px (image centre)\n");
}

void vtkMTFNCArmCamera::SetImageSize(int width, int height) {
  if (width == this->ImageSize[0] && height == this->ImageSize[1]) return;
  this->ImageSize[0] = width;
  this->ImageSize[1] = height;
  if (!this->PrincipalPointSet) {
    this->PrincipalPoint[0] = (width - 1) / 2.0;
    this->PrincipalPoint[1] = (height - 1) / 2.0;
  }
  this->Modified();
}

void vtkMTFNCArmCamera::SetPrincipalPoint(double u, double v) {
  if (this->PrincipalPointSet && u == this->PrincipalPoint[0] && v == this->PrincipalPoint[1]) return;
  this->PrincipalPoint[0] = u;
  this->PrincipalPoint[1] = v;
  this->PrincipalPointSet = true;
  this->Modified();
}

void vtkMTFNCArmCamera::UseImageCentre() {
  this->PrincipalPointSet = false;
  this->PrincipalPoint[0] = (this->ImageSize[0] - 1) / 2.0;
  this->PrincipalPoint[1] = (this->ImageSize[1] - 1) / 2.0;
  this->Modified();
}

bool vtkMTFNCArmCamera::ReadJSON(const char* path) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!path) throw mtfn::InputError("ReadJSON: no path given");
    const mtfn::CArmSpec spec = mtfn::readCArm(path);
    mtfnvtk::fromCamera(spec.camera(), this);
    if (!spec.principalPoint) this->UseImageCentre();
  });
}

bool vtkMTFNCArmCamera::GetIntrinsicMatrix(vtkMatrix3x3* K) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!K) throw mtfn::InputError("GetIntrinsicMatrix: no output matrix given");
    const mtfn::Mat3 k = mtfnvtk::toCamera(this, "GetIntrinsicMatrix").K();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) K->SetElement(r, c, k(r, c));
  });
}

bool vtkMTFNCArmCamera::GetProjectionMatrix(vtkMatrix4x4* XToSource, vtkMatrix4x4* P) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!P) throw mtfn::InputError("GetProjectionMatrix: no output matrix given");
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this, "GetProjectionMatrix");
    mtfnvtk::fromMat34(camera.projectionMatrix(mtfnvtk::toMat4(XToSource, "GetProjectionMatrix: XToSource")), P);
  });
}

bool vtkMTFNCArmCamera::ProjectPoint(vtkMatrix4x4* XToSource, const double p[3], double uv[2]) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this, "ProjectPoint");
    const mtfn::Vec3 x =
        mtfn::transformPoint(mtfnvtk::toMat4(XToSource, "ProjectPoint: XToSource"), mtfn::Vec3(p[0], p[1], p[2]));
    if (!(x.z() > 0))
      throw mtfn::InputError("ProjectPoint: the point is at or behind the focal spot (z = " + std::to_string(x.z()) +
                             " mm in Source)");
    const mtfn::Vec2 q = camera.project(x);
    uv[0] = q.x();
    uv[1] = q.y();
  });
}

bool vtkMTFNCArmCamera::GetCameraAtLevel(int k, vtkMTFNCArmCamera* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!out) throw mtfn::InputError("GetCameraAtLevel: no output camera given");
    if (k < 1) throw mtfn::InputError("GetCameraAtLevel: the level must be >= 1 (got " + std::to_string(k) + ")");
    mtfnvtk::fromCamera(mtfnvtk::toCamera(this, "GetCameraAtLevel").atLevel(k), out);
  });
}

void vtkMTFNCArmCamera::DeepCopy(vtkMTFNCArmCamera* other) {
  if (!other) return;
  this->ImageSize[0] = other->ImageSize[0];
  this->ImageSize[1] = other->ImageSize[1];
  this->PixelSpacing[0] = other->PixelSpacing[0];
  this->PixelSpacing[1] = other->PixelSpacing[1];
  this->SID = other->SID;
  this->PrincipalPoint[0] = other->PrincipalPoint[0];
  this->PrincipalPoint[1] = other->PrincipalPoint[1];
  this->PrincipalPointSet = other->PrincipalPointSet;
  this->Modified();
}
