#pragma once
// Base of the vtkMTFN classes that are plain objects (not pipeline algorithms): the error
// API every vtkMTFN class offers. An engine error (bad input, failed processing) never
// escapes as a C++ exception: the method returns false (or an empty result), the kind and
// message are kept here, and vtkErrorMacro reports the message, which fires
// vtkCommand::ErrorEvent (call data: the message) on observers of this object.
#include "vtkMTFNModule.h"

#include <vtkObject.h>

#include <string>

class VTKMTFN_EXPORT vtkMTFNObject : public vtkObject {
public:
  vtkTypeMacro(vtkMTFNObject, vtkObject);
  void PrintSelf(ostream& os, vtkIndent indent) override;

  /// 0: the last call succeeded; 2: invalid input (the engine's InputError); 3: the
  /// processing failed (ProcessingError); 1: another error. As the command line's exit codes.
  int GetLastErrorKind() const { return this->LastErrorKind; }
  /// The message of the last error ("" when none).
  const char* GetLastErrorMessage() const { return this->LastErrorMessage.c_str(); }
  void ClearLastError();

protected:
  vtkMTFNObject() = default;
  ~vtkMTFNObject() override = default;

  /// Record and report an error (the kinds of GetLastErrorKind).
  void SetLastError(int kind, const std::string& message);
  int LastErrorKind = 0;
  std::string LastErrorMessage;

private:
  vtkMTFNObject(const vtkMTFNObject&) = delete;
  void operator=(const vtkMTFNObject&) = delete;
};
