#include "vtkMTFNFrameDefinition.h"

#include "vtkMTFNConvert.h"
#include "vtkMTFNErrorGuard.h"

#include "Case/CaseData.h"
#include "IO/CaseIO.h"

#include <vtkObjectFactory.h>
#include <vtkPoints.h>

#include <cmath>

vtkStandardNewMacro(vtkMTFNFrameDefinition);

vtkMTFNFrameDefinition::vtkMTFNFrameDefinition() : Definition(new mtfn::FrameDefinition) {}
vtkMTFNFrameDefinition::~vtkMTFNFrameDefinition() = default;

void vtkMTFNFrameDefinition::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "Name: " << this->Definition->name << "\n";
  os << indent << "NumberOfFiducials: " << this->Definition->fiducials.size() << "\n";
}

const mtfn::FrameDefinition& vtkMTFNFrameDefinition::GetDefinition() const { return *this->Definition; }

void vtkMTFNFrameDefinition::SetDefinition(const mtfn::FrameDefinition& definition) {
  *this->Definition = definition;
  this->Modified();
}

bool vtkMTFNFrameDefinition::ReadJSON(const char* path) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (!path) throw mtfn::InputError("ReadJSON: no path given");
    *this->Definition = mtfn::readFrame(path);
    this->Modified();
  });
}

int vtkMTFNFrameDefinition::GetNumberOfFiducials() { return static_cast<int>(this->Definition->fiducials.size()); }

void vtkMTFNFrameDefinition::GetFiducialCenters(vtkPoints* out) {
  if (!out) return;
  std::vector<mtfn::Vec3> c;
  for (const auto& f : this->Definition->fiducials) c.push_back(f.center);
  mtfnvtk::fromPoints(c, out);
}

namespace {
bool inRange(const mtfn::FrameDefinition& d, int n) { return n >= 0 && n < static_cast<int>(d.fiducials.size()); }
} // namespace

int vtkMTFNFrameDefinition::GetFiducialId(int n) {
  return inRange(*this->Definition, n) ? this->Definition->fiducials[n].id : -1;
}

int vtkMTFNFrameDefinition::GetFiducialLayer(int n) {
  if (!inRange(*this->Definition, n)) return -1;
  return this->Definition->fiducials[n].layer == mtfn::Fiducial::Layer::Top ? 1 : 0;
}

double vtkMTFNFrameDefinition::GetFiducialDiameter(int n) {
  return inRange(*this->Definition, n) ? this->Definition->fiducials[n].diameter : 0.0;
}

bool vtkMTFNFrameDefinition::AddFiducial(int id, int layer, double x, double y, double z, double diameter) {
  this->ClearLastError();
  return mtfnvtk::guard(MTFN_RECORDER, [&] {
    if (layer != 0 && layer != 1) throw mtfn::InputError("AddFiducial: layer must be 0 (bottom) or 1 (top)");
    if (!(diameter > 0) || !std::isfinite(diameter)) throw mtfn::InputError("AddFiducial: diameter must be > 0 mm");
    if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z))
      throw mtfn::InputError("AddFiducial: the centre must be finite");
    for (const auto& f : this->Definition->fiducials)
      if (f.id == id) throw mtfn::InputError("AddFiducial: id " + std::to_string(id) + " is already defined");
    mtfn::Fiducial f;
    f.id = id;
    f.layer = layer ? mtfn::Fiducial::Layer::Top : mtfn::Fiducial::Layer::Bottom;
    f.center = mtfn::Vec3(x, y, z);
    f.diameter = diameter;
    this->Definition->fiducials.push_back(f);
    this->Modified();
  });
}

void vtkMTFNFrameDefinition::RemoveAllFiducials() {
  this->Definition->fiducials.clear();
  this->Modified();
}
