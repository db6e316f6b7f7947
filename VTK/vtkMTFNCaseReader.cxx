#include "vtkMTFNCaseReader.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"
#include "vtkMTFNFrameDefinition.h"

#include "IO/CaseFolder.h"
#include "IO/CaseIO.h"
#include "IO/VolumeIO.h"

#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPoints.h>

#include <cstdio>

vtkStandardNewMacro(vtkMTFNCaseReader);

struct vtkMTFNCaseReader::Internals {
  mtfn::EvaluationCase c;
  bool read = false;
};

vtkMTFNCaseReader::vtkMTFNCaseReader() : Internal(new Internals) {}
vtkMTFNCaseReader::~vtkMTFNCaseReader() = default;

bool vtkMTFNCaseReader::ReadCase(const char* folder) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!folder) throw mtfn::InputError("ReadCase: no folder given");
    this->Internal->c = mtfn::readCase(folder);
    this->Internal->read = true;
    this->Modified();
  });
}

const char* vtkMTFNCaseReader::GetCTPath() { return this->Internal->c.ctPath.c_str(); }

bool vtkMTFNCaseReader::ReadCT(vtkImageData* out) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!this->Internal->read) throw mtfn::InputError("ReadCT: no case read (call ReadCase first)");
    if (this->Internal->c.ctPath.empty())
      throw mtfn::InputError("ReadCT: the case " + this->Internal->c.folder + " has no CT");
    if (!out) throw mtfn::InputError("ReadCT: no output image given");
    mtfnvtk::fromVolume(mtfn::readVolume(this->Internal->c.ctPath), out);
  });
}

void vtkMTFNCaseReader::GetFluoro(vtkImageData* out) {
  if (out && this->Internal->read)
    mtfnvtk::fromImage(this->Internal->c.fluoroLineIntegral, this->Internal->c.carm.pixelSpacing.x(),
                       this->Internal->c.carm.pixelSpacing.y(), out);
}

void vtkMTFNCaseReader::GetCamera(vtkMTFNCArmCamera* out) {
  if (!out || !this->Internal->read) return;
  mtfnvtk::fromCamera(this->Internal->c.carm.camera(), out);
  if (!this->Internal->c.carm.principalPoint) out->UseImageCentre();
}

void vtkMTFNCaseReader::GetFrame(vtkMTFNFrameDefinition* out) {
  if (!out || !this->Internal->read) return;
  out->SetDefinition(this->Internal->c.frame);
}

void vtkMTFNCaseReader::GetInitPatientToFG(vtkMatrix4x4* out) {
  if (out && this->Internal->read) mtfnvtk::fromMat4(this->Internal->c.initPatientToFG, out);
}

bool vtkMTFNCaseReader::GetHasTruth() { return this->Internal->read && this->Internal->c.truth.has_value(); }

bool vtkMTFNCaseReader::GetTruthFGToSource(vtkMatrix4x4* out) {
  if (!out || !this->GetHasTruth()) return false;
  mtfnvtk::fromMat4(this->Internal->c.truth->FGToSource, out);
  return true;
}

bool vtkMTFNCaseReader::GetTruthPatientToSource(vtkMatrix4x4* out) {
  if (!out || !this->GetHasTruth()) return false;
  mtfnvtk::fromMat4(this->Internal->c.truth->PatientToSource, out);
  return true;
}

void vtkMTFNCaseReader::GetTargets(vtkPoints* out) {
  if (out) mtfnvtk::fromPoints(this->Internal->read ? this->Internal->c.targets : std::vector<mtfn::Vec3>{}, out);
}
