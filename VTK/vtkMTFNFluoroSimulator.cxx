#include "vtkMTFNFluoroSimulator.h"

#include "vtkMTFNCArmCamera.h"
#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"
#include "vtkMTFNFrameDefinition.h"

#include "Case/CaseData.h"
#include "Simulation/CaseScenario.h"
#include "Simulation/FluoroSimulator.h"

#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkObjectFactory.h>

vtkStandardNewMacro(vtkMTFNFluoroSimulator);
vtkCxxSetObjectMacro(vtkMTFNFluoroSimulator, CTImage, vtkImageData);
vtkCxxSetObjectMacro(vtkMTFNFluoroSimulator, IJKToLPSMatrix, vtkMatrix4x4);
vtkCxxSetObjectMacro(vtkMTFNFluoroSimulator, Camera, vtkMTFNCArmCamera);
vtkCxxSetObjectMacro(vtkMTFNFluoroSimulator, Frame, vtkMTFNFrameDefinition);

struct vtkMTFNFluoroSimulator::Internals {
  mtfn::SimulatedFluoro image;
  double su = 1, sv = 1;
};

vtkMTFNFluoroSimulator::vtkMTFNFluoroSimulator()
    : PatientToSource(vtkMatrix4x4::New()), FGToSource(vtkMatrix4x4::New()), Internal(new Internals) {
  const mtfn::SimulationOptions defaults;
  this->Photons = defaults.photons;
  this->FocalSpotMm = defaults.focalSpot;
}

vtkMTFNFluoroSimulator::~vtkMTFNFluoroSimulator() {
  this->SetCTImage(nullptr);
  this->SetIJKToLPSMatrix(nullptr);
  this->SetCamera(nullptr);
  this->SetFrame(nullptr);
  this->PatientToSource->Delete();
  this->FGToSource->Delete();
}

void vtkMTFNFluoroSimulator::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Photons: " << this->Photons << "\n";
  os << indent << "FocalSpotMm: " << this->FocalSpotMm << "\n";
  os << indent << "Noise: " << this->Noise << "\n";
}

bool vtkMTFNFluoroSimulator::SetPosesFromAngles(double primaryDeg, double secondaryDeg, double sodMm,
                                                double fgDepthMm) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::VolumeF ct = mtfnvtk::toVolume(this->CTImage, this->IJKToLPSMatrix, "SetPosesFromAngles: CTImage");
    mtfn::CaseScenario s;
    s.primaryDeg = primaryDeg;
    s.secondaryDeg = secondaryDeg;
    s.sod = sodMm;
    s.fgDepth = fgDepthMm;
    const mtfn::CasePoses p = mtfn::makeCasePoses(s, ct.center());
    mtfnvtk::fromMat4(p.patientToSource, this->PatientToSource);
    mtfnvtk::fromMat4(p.FGToSource, this->FGToSource);
    this->Modified();
  });
}

bool vtkMTFNFluoroSimulator::Simulate() {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    const mtfn::VolumeF ct = mtfnvtk::toVolume(this->CTImage, this->IJKToLPSMatrix, "vtkMTFNFluoroSimulator: CTImage");
    const mtfn::CArmCamera camera = mtfnvtk::toCamera(this->Camera, "vtkMTFNFluoroSimulator: Camera");
    mtfn::SimulationOptions o;
    o.photons = this->Photons;
    o.focalSpot = this->FocalSpotMm;
    o.noise = this->Noise;
    o.seed = static_cast<std::uint64_t>(this->Seed);
    o.threads = this->NumberOfThreads;
    o.includeFrame = this->Frame != nullptr;
    const mtfn::FrameDefinition none;
    this->Internal->image =
        mtfn::simulateFluoro(ct, this->Frame ? this->Frame->GetDefinition() : none, camera,
                             mtfnvtk::toMat4(this->PatientToSource, "vtkMTFNFluoroSimulator: PatientToSource"),
                             mtfnvtk::toMat4(this->FGToSource, "vtkMTFNFluoroSimulator: FGToSource"), o);
    this->Internal->su = camera.pixelSpacing().x();
    this->Internal->sv = camera.pixelSpacing().y();
    this->Modified();
  });
}

void vtkMTFNFluoroSimulator::GetLineIntegral(vtkImageData* out) {
  if (out && !this->Internal->image.lineIntegral.empty())
    mtfnvtk::fromImage(this->Internal->image.lineIntegral, this->Internal->su, this->Internal->sv, out);
}

void vtkMTFNFluoroSimulator::GetCounts(vtkImageData* out) {
  if (out && !this->Internal->image.counts.empty())
    mtfnvtk::fromImage(this->Internal->image.counts, this->Internal->su, this->Internal->sv, out);
}

void vtkMTFNFluoroSimulator::GetNoiseFree(vtkImageData* out) {
  if (out && !this->Internal->image.noiseFree.empty())
    mtfnvtk::fromImage(this->Internal->image.noiseFree, this->Internal->su, this->Internal->sv, out);
}
