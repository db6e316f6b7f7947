#include "vtkMTFNObject.h"

void vtkMTFNObject::PrintSelf(ostream& os, vtkIndent indent) {
  this->Superclass::PrintSelf(os, indent);
  os << indent << "LastErrorKind: " << this->LastErrorKind << "\n";
  os << indent << "LastErrorMessage: " << this->LastErrorMessage << "\n";
}

void vtkMTFNObject::ClearLastError() {
  this->LastErrorKind = 0;
  this->LastErrorMessage.clear();
}

void vtkMTFNObject::SetLastError(int kind, const std::string& message) {
  this->LastErrorKind = kind;
  this->LastErrorMessage = message;
  vtkErrorMacro(<< message);
}
