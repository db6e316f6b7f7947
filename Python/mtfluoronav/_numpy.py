"""numpy views of the VTK types the vtkMTFN classes exchange (vtk.util.numpy_support)."""
import numpy as np
from vtkmodules.util import numpy_support
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkCommonMath import vtkMatrix3x3, vtkMatrix4x4


def image_to_numpy(image):
    """The scalars of a vtkImageData as an array indexed [k, j, i] (a 2D image: [v, u]).

    A view on VTK's memory where the type allows it: copy it before the image changes.
    """
    nx, ny, nz = image.GetDimensions()
    a = numpy_support.vtk_to_numpy(image.GetPointData().GetScalars())
    if a.ndim > 1:
        a = a[:, 0]
    return a.reshape((ny, nx)) if nz == 1 else a.reshape((nz, ny, nx))


def numpy_to_image(array, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), direction=None):
    """A vtkImageData from an array indexed [k, j, i] (3D) or [v, u] (2D), copied.

    `direction` (3x3, columns the LPS directions of the i, j, k axes) goes to VTK 9.1's
    DirectionMatrix: voxel centre = origin + direction diag(spacing) (i, j, k), mm.
    """
    a = np.ascontiguousarray(array)
    if a.ndim == 2:
        a = a[np.newaxis]
    if a.ndim != 3:
        raise ValueError("numpy_to_image: a 2D or 3D array is needed (got %d dimensions)" % a.ndim)
    image = vtkImageData()
    image.SetDimensions(a.shape[2], a.shape[1], a.shape[0])
    image.SetSpacing(*[float(s) for s in spacing])
    image.SetOrigin(*[float(o) for o in origin])
    if direction is not None:
        d = np.asarray(direction, dtype=float)
        if d.shape != (3, 3):
            raise ValueError("numpy_to_image: direction must be 3x3")
        image.SetDirectionMatrix(d.ravel().tolist())
    scalars = numpy_support.numpy_to_vtk(a.ravel(), deep=True)
    scalars.SetName("ImageScalars")
    image.GetPointData().SetScalars(scalars)
    return image


def matrix_to_numpy(matrix):
    """A vtkMatrix4x4 or vtkMatrix3x3 as a numpy array (copied)."""
    n = 4 if isinstance(matrix, vtkMatrix4x4) else 3
    return np.array([[matrix.GetElement(r, c) for c in range(n)] for r in range(n)])


def numpy_to_matrix(array):
    """A 4x4 (vtkMatrix4x4), 3x4 (a projection; vtkMatrix4x4 with row 3 = 0 0 0 1) or 3x3
    (vtkMatrix3x3) array as a VTK matrix."""
    a = np.asarray(array, dtype=float)
    if a.shape == (3, 4):
        a = np.vstack([a, [0.0, 0.0, 0.0, 1.0]])
    if a.shape == (4, 4):
        m = vtkMatrix4x4()
    elif a.shape == (3, 3):
        m = vtkMatrix3x3()
    else:
        raise ValueError("numpy_to_matrix: a 4x4, 3x4 or 3x3 array is needed (got %s)" % (a.shape,))
    m.DeepCopy(a.ravel().tolist())
    return m


def points_to_numpy(points):
    """A vtkPoints as an n x 3 array (copied)."""
    if points.GetNumberOfPoints() == 0:
        return np.zeros((0, 3))
    return numpy_support.vtk_to_numpy(points.GetData()).astype(float).reshape(-1, 3)


def numpy_to_points(array):
    """An n x 3 array as a vtkPoints (double, copied)."""
    a = np.ascontiguousarray(np.asarray(array, dtype=float).reshape(-1, 3))
    points = vtkPoints()
    points.SetDataTypeToDouble()
    points.SetData(numpy_support.numpy_to_vtk(a, deep=True))
    return points
