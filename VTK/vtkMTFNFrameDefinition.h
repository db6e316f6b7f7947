#pragma once
// The mounting frame's definition (frame.json): its fiducials in the FG frame (mm), each with
// an id, a layer (0 bottom, 1 top) and a diameter. Read from a file or built point by point.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkPoints;
#ifndef __VTK_WRAP__
namespace mtfn {
struct FrameDefinition;
}
#endif

class VTKMTFN_EXPORT vtkMTFNFrameDefinition : public vtkMTFNObject {
public:
  static vtkMTFNFrameDefinition* New();
  vtkTypeMacro(vtkMTFNFrameDefinition, vtkMTFNObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// Read a frame.json (a case's copy or Resources/Frames/*.frame.json).
  bool ReadJSON(const char* path);
  int GetNumberOfFiducials();
  /// Centres of the fiducials in FG (mm), in the definition's order.
  void GetFiducialCenters(vtkPoints* out);
  int GetFiducialId(int n);
  int GetFiducialLayer(int n); ///< 0 bottom, 1 top; -1 for a bad index
  double GetFiducialDiameter(int n);
  /// Add one fiducial (FG, mm); layer 0 bottom, 1 top.
  bool AddFiducial(int id, int layer, double x, double y, double z, double diameter);
  void RemoveAllFiducials();

#ifndef __VTK_WRAP__
  /// The engine's definition (for the other vtkMTFN classes).
  const mtfn::FrameDefinition& GetDefinition() const;
  void SetDefinition(const mtfn::FrameDefinition& definition);
#endif

protected:
  vtkMTFNFrameDefinition();
  ~vtkMTFNFrameDefinition() override;

private:
  vtkMTFNFrameDefinition(const vtkMTFNFrameDefinition&) = delete;
  void operator=(const vtkMTFNFrameDefinition&) = delete;
  std::unique_ptr<mtfn::FrameDefinition> Definition;
};
