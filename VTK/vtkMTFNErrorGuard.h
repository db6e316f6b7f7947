#pragma once
// How the vtkMTFN classes turn the engine's exceptions into VTK's error reporting (private,
// not wrapped). VTK's Python wrapper does not translate C++ exceptions: one escaping a
// wrapped method would terminate the interpreter. So every method that calls the engine
// runs it through guard(): the exception is caught and handed to the object's
// SetLastError(kind, message), which keeps it (GetLastErrorKind / GetLastErrorMessage) and
// reports it with vtkErrorMacro (vtkCommand::ErrorEvent, call data the message). The
// Python package (Python/mtfluoronav/__init__.py) raises from the kept kind and message.
#include "Core/Error.h"

#include <exception>
#include <new>
#include <string>

namespace mtfnvtk {

/// Kinds, numbered as the command line's exit codes (InputError -> 2, ProcessingError -> 3);
/// 1 is any other exception (a bug or an exhausted resource, never expected).
enum ErrorKind { NoError = 0, OtherError = 1, InputErrorKind = 2, ProcessingErrorKind = 3 };

/// Run f(); on an exception call record(kind, message). Returns whether f() completed.
template <class Record, class F>
bool guard(Record&& record, F&& f) {
  try {
    f();
    return true;
  } catch (const mtfn::InputError& e) { record(InputErrorKind, e.what()); } catch (const mtfn::ProcessingError& e) {
    record(ProcessingErrorKind, e.what());
  } catch (const std::bad_alloc&) { record(OtherError, "out of memory"); } catch (const std::exception& e) {
    record(OtherError, e.what());
  } catch (...) { record(OtherError, "unknown error"); }
  return false;
}

} // namespace mtfnvtk

/// The recorder of a vtkMTFN object, for guard() inside its own methods.
#define MTFN_RECORDER [this](int kind, const std::string& message) { this->SetLastError(kind, message); }
