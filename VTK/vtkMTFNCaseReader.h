#pragma once
// An evaluation case folder (Docs/Conventions.md; carm.json, frame.json, init.json,
// fluoro image, optional truth.json and targets.csv, the CT) read with the engine's readers:
// the fluoro image comes converted to the line-integral domain and flipped as carm.json
// says, once, as every engine algorithm expects it.
#include "vtkMTFNModule.h"
#include "vtkMTFNObject.h"

#include <memory>

class vtkImageData;
class vtkMatrix4x4;
class vtkPoints;
class vtkMTFNCArmCamera;
class vtkMTFNFrameDefinition;

class VTKMTFN_EXPORT vtkMTFNCaseReader : public vtkMTFNObject {
public:
  static vtkMTFNCaseReader* New();
  vtkTypeMacro(vtkMTFNCaseReader, vtkMTFNObject);

  /// Read the case's files (not its CT: ReadCT). False when one is missing or malformed.
  bool ReadCase(const char* folder);
  /// The CT's path ("" before ReadCase).
  const char* GetCTPath();
  /// Read the CT (HU; LPS geometry with its direction matrix).
  bool ReadCT(vtkImageData* out);

  /// The fluoro image in the line-integral domain (W x H x 1 float, spacing the pixel spacing).
  void GetFluoro(vtkImageData* out);
  void GetCamera(vtkMTFNCArmCamera* out);
  void GetFrame(vtkMTFNFrameDefinition* out);
  /// T_Patient^FG of init.json.
  void GetInitPatientToFG(vtkMatrix4x4* out);
  /// truth.json's T_FG^Source and T_Patient^Source; false (outputs untouched) without truth.
  bool GetHasTruth();
  bool GetTruthFGToSource(vtkMatrix4x4* out);
  bool GetTruthPatientToSource(vtkMatrix4x4* out);
  /// targets.csv's points (Patient, mm); none without the file.
  void GetTargets(vtkPoints* out);

protected:
  vtkMTFNCaseReader();
  ~vtkMTFNCaseReader() override;

private:
  vtkMTFNCaseReader(const vtkMTFNCaseReader&) = delete;
  void operator=(const vtkMTFNCaseReader&) = delete;
  struct Internals;
  std::unique_ptr<Internals> Internal;
};
