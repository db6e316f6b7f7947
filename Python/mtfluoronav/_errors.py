"""Engine errors as Python exceptions.

VTK's Python wrapper does not translate C++ exceptions, so the C++ classes catch the engine's
exceptions themselves, keep the kind and the message (GetLastErrorKind, GetLastErrorMessage)
and report them with vtkErrorMacro (an ErrorEvent carrying the message). The classes this
package exports are thin Python subclasses of the wrapped ones whose methods raise the kept
error as an exception after the call.
"""
import functools


class EngineError(RuntimeError):
    """An error of the MTFluoroNav engine; `kind` as the command line's exit codes."""

    kind = 1


class InputError(EngineError, ValueError):
    """Invalid input: a malformed file, a non-rigid matrix, an impossible geometry."""

    kind = 2


class ProcessingError(EngineError):
    """Valid input on which the processing failed (too few fiducials, no convergence)."""

    kind = 3


_BY_KIND = {2: InputError, 3: ProcessingError}
# The error API itself must not clear or check the kept error.
_UNCHECKED = {"GetLastErrorKind", "GetLastErrorMessage", "ClearLastError"}


def raise_if_failed(obj):
    """Raise the error `obj` (a vtkMTFN object) keeps, if any."""
    kind = obj.GetLastErrorKind()
    if kind:
        message = obj.GetLastErrorMessage()
        obj.ClearLastError()
        raise _BY_KIND.get(kind, EngineError)(message)


def _checked_method(name, method):
    @functools.wraps(method)
    def call(self, *args, **kwargs):
        self.ClearLastError()
        result = method(self, *args, **kwargs)
        raise_if_failed(self)
        return result

    call.__name__ = name
    return call


def checked_class(cls):
    """A subclass of the wrapped class `cls` whose public methods raise the engine's errors.

    Every public method is checked, inherited ones included (Update() of a filter runs the
    engine). Errors raised inside a pipeline update started from a downstream filter reach
    Python only as the ErrorEvent: call Update() on the vtkMTFN filter itself to get the
    exception.
    """
    namespace = {"__doc__": cls.__doc__, "__module__": "mtfluoronav"}
    for name in dir(cls):
        if name.startswith("_") or name in _UNCHECKED:
            continue
        attr = getattr(cls, name)
        # Methods of the wrapped classes are method descriptors; skip constants and nested types.
        if callable(attr) and not isinstance(attr, type):
            namespace[name] = _checked_method(name, attr)
    return type(cls.__name__, (cls,), namespace)
