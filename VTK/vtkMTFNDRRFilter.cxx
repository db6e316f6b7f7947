#include "vtkMTFNDRRFilter.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "DRR/AttenuationVolume.h"
#include "DRR/RayCaster.h"
#include "DRR/SiddonTracer.h"

#include <vtkDataObject.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkInformation.h>
#include <vtkInformationVector.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>
#include <vtkPointData.h>
#include <vtkStreamingDemandDrivenPipeline.h>

#include <algorithm>

vtkStandardNewMacro(vtkMTFNDRRFilter);
vtkCxxSetObjectMacro(vtkMTFNDRRFilter, Camera, vtkMTFNCArmCamera);
vtkCxxSetObjectMacro(vtkMTFNDRRFilter, PatientToSource, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNDRRFilter, IJKToLPSMatrix, vtkMatrix4x4);

// The attenuation volume of the last CT, and what it was made from: rebuilding it from a
// 26 M voxel CT takes longer than a DRR, and a pose sweep re-casts many times.
struct vtkMTFNDRRFilter::Internals {
  mtfn::AttenuationVolume volume;
  vtkImageData* image = nullptr;
  vtkMTimeType imageTime = 0, ijkTime = 0;
  bool ijkSet = false;
  double muWater = 0;
  bool valid = false;
};

vtkMTFNDRRFilter::vtkMTFNDRRFilter() : MuWater(mtfn::kMuWater70keV), Internal(new Internals) {
  this->SetNumberOfInputPorts(1);
  this->SetNumberOfOutputPorts(1);
}

vtkMTFNDRRFilter::~vtkMTFNDRRFilter() {
  this->SetCamera(nullptr);
  this->SetPatientToSource(nullptr);
  this->SetIJKToLPSMatrix(nullptr);
}

void vtkMTFNDRRFilter::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Camera: " << this->Camera << "\n";
  os << indent << "PatientToSource: " << this->PatientToSource << "\n";
  os << indent << "IJKToLPSMatrix: " << this->IJKToLPSMatrix << "\n";
  os << indent << "Level: " << this->Level << "\n";
  os << indent << "MuWater: " << this->MuWater << " 1/mm\n";
  os << indent << "StepMm: " << this->StepMm << "\n";
  os << indent << "Sampling: " << (this->Sampling ? "voxel-planes" : "uniform") << "\n";
  os << indent << "Exact: " << this->Exact << "\n";
  os << indent << "NumberOfThreads: " << this->NumberOfThreads << "\n";
  os << indent << "LastErrorKind: " << this->LastErrorKind << "\n";
  os << indent << "LastErrorMessage: " << this->LastErrorMessage << "\n";
}

void vtkMTFNDRRFilter::ClearLastError() {
  this->LastErrorKind = 0;
  this->LastErrorMessage.clear();
}

void vtkMTFNDRRFilter::SetLastError(int kind, const std::string& message) {
  this->LastErrorKind = kind;
  this->LastErrorMessage = message;
  vtkErrorMacro(<< message);
}

vtkMTimeType vtkMTFNDRRFilter::GetMTime() {
  vtkMTimeType t = this->Superclass::GetMTime();
  for (vtkObject* o : {static_cast<vtkObject*>(this->Camera), static_cast<vtkObject*>(this->PatientToSource),
                       static_cast<vtkObject*>(this->IJKToLPSMatrix)})
    if (o) t = std::max(t, o->GetMTime());
  return t;
}

int vtkMTFNDRRFilter::FillInputPortInformation(int, vtkInformation* info) {
  info->Set(vtkAlgorithm::INPUT_REQUIRED_DATA_TYPE(), "vtkImageData");
  return 1;
}

int vtkMTFNDRRFilter::RequestInformation(vtkInformation*, vtkInformationVector**, vtkInformationVector* outputVector) {
  // Each pipeline pass starts here: an error of an earlier pass is forgotten.
  this->ClearLastError();
  vtkInformation* outInfo = outputVector->GetInformationObject(0);
  return mtfnvtk::guard(MTFN_RECORDER,
                        [&] {
                          if (this->Level < 1)
                            throw mtfn::InputError("vtkMTFNDRRFilter: Level must be >= 1 (got " +
                                                   std::to_string(this->Level) + ")");
                          const mtfn::CArmCamera camera =
                              mtfnvtk::toCamera(this->Camera, "vtkMTFNDRRFilter: Camera").atLevel(this->Level);
                          if (camera.width() < 1 || camera.height() < 1)
                            throw mtfn::InputError("vtkMTFNDRRFilter: the camera has no pixels at level " +
                                                   std::to_string(this->Level));
                          int extent[6] = {0, camera.width() - 1, 0, camera.height() - 1, 0, 0};
                          double spacing[3] = {camera.pixelSpacing().x(), camera.pixelSpacing().y(), 1};
                          double origin[3] = {0, 0, 0};
                          outInfo->Set(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT(), extent, 6);
                          outInfo->Set(vtkDataObject::SPACING(), spacing, 3);
                          outInfo->Set(vtkDataObject::ORIGIN(), origin, 3);
                          vtkDataObject::SetPointDataActiveScalarInfo(outInfo, VTK_FLOAT, 1);
                        })
             ? 1
             : 0;
}

int vtkMTFNDRRFilter::RequestUpdateExtent(vtkInformation*, vtkInformationVector** inputVector, vtkInformationVector*) {
  // The ray caster needs the whole CT whatever part of the DRR is asked for.
  vtkInformation* inInfo = inputVector[0]->GetInformationObject(0);
  if (inInfo && inInfo->Has(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()))
    inInfo->Set(vtkStreamingDemandDrivenPipeline::UPDATE_EXTENT(),
                inInfo->Get(vtkStreamingDemandDrivenPipeline::WHOLE_EXTENT()), 6);
  return 1;
}

int vtkMTFNDRRFilter::RequestData(vtkInformation*, vtkInformationVector** inputVector,
                                  vtkInformationVector* outputVector) {
  vtkImageData* output = vtkImageData::GetData(outputVector);
  vtkImageData* input = vtkImageData::GetData(inputVector[0]);
  const bool ok = mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!input) throw mtfn::InputError("vtkMTFNDRRFilter: no input CT");
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this->Camera, "vtkMTFNDRRFilter: Camera").atLevel(this->Level);
    const mtfn::Mat4 patientToSource = mtfnvtk::toMat4(this->PatientToSource, "vtkMTFNDRRFilter: PatientToSource");
    Internals& c = *this->Internal;
    const vtkMTimeType ijkTime = this->IJKToLPSMatrix ? this->IJKToLPSMatrix->GetMTime() : 0;
    if (!c.valid || c.image != input || c.imageTime != input->GetMTime() ||
        c.ijkSet != (this->IJKToLPSMatrix != nullptr) || c.ijkTime != ijkTime || c.muWater != this->MuWater) {
      c.valid = false;
      c.volume = mtfn::AttenuationVolume();
      mtfn::AttenuationOptions ao;
      ao.muWater = this->MuWater;
      ao.threads = this->NumberOfThreads;
      c.volume = mtfn::AttenuationVolume::fromCT(
          mtfnvtk::toVolume(input, this->IJKToLPSMatrix, "vtkMTFNDRRFilter: input CT"), ao);
      c.image = input;
      c.imageTime = input->GetMTime();
      c.ijkSet = this->IJKToLPSMatrix != nullptr;
      c.ijkTime = ijkTime;
      c.muWater = this->MuWater;
      c.valid = true;
    }
    cv::Mat drr;
    if (this->Exact) {
      drr = mtfn::siddonDrr(c.volume, camera, patientToSource, this->NumberOfThreads);
    } else {
      mtfn::RayCastOptions ro;
      ro.threads = this->NumberOfThreads;
      ro.sampling = this->Sampling == 1 ? mtfn::RaySampling::VoxelPlanes : mtfn::RaySampling::Uniform;
      if (this->StepMm != 0) ro.stepMm = this->StepMm;
      drr = mtfn::castDrr(c.volume, camera, patientToSource, ro);
    }
    mtfnvtk::fromImage(drr, camera.pixelSpacing().x(), camera.pixelSpacing().y(), output);
  });
  if (!ok) output->Initialize();
  return ok ? 1 : 0;
}
