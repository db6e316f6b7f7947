"""mtfluoronav: the MTFluoroNav engine from Python, without Slicer.

The vtkMTFN* classes (VTK-level, over the C++ engine) exchange vtkImageData, vtkMatrix4x4 and
vtkPoints; the numpy helpers below convert those. Conventions (Docs/Conventions.md): mm,
radians inside, T_B^A written BToA maps frame B to frame A, CT in HU in LPS, the C-arm's
Source frame with the detector at z = SID.

Engine errors arrive as exceptions: InputError (invalid input) or ProcessingError (the
processing failed), both EngineError, with the engine's message. The same classes unchecked
are in mtfluoronav.vtkMTFN (errors then only as ErrorEvent and GetLastErrorMessage()).
"""
from . import vtkMTFN as _wrapped
from ._errors import EngineError, InputError, ProcessingError, checked_class, raise_if_failed
from ._numpy import (image_to_numpy, matrix_to_numpy, numpy_to_image, numpy_to_matrix, numpy_to_points,
                     points_to_numpy)

__all__ = ["EngineError", "InputError", "ProcessingError", "raise_if_failed", "image_to_numpy",
           "numpy_to_image", "matrix_to_numpy", "numpy_to_matrix", "points_to_numpy", "numpy_to_points"]

for _name in dir(_wrapped):
    if _name.startswith("vtkMTFN"):
        globals()[_name] = checked_class(getattr(_wrapped, _name))
        __all__.append(_name)
del _name
