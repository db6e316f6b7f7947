"""The tracker-calibration session of the panel: the stylus tip is placed on each pyramid
sphere in protocol order (ascending id) and a point is collected per sphere; then T_MT^FG is
fitted by the engine (vtkMTFNTrackerCalibration) and its FRE shown.

`engine` is any namespace holding the vtkMTFN classes: `slicer` in Slicer, `mtfluoronav` here.
Errors are read from the object (GetLastErrorKind), so the plain wrapped classes do.
"""
import numpy as np


class CalibrationError(RuntimeError):
    pass


def tip_in_tracker(stylus_to_tracker, tip_in_stylus):
    """T_Stylus^MT r_tip (mm)."""
    T = np.asarray(stylus_to_tracker, dtype=float)
    return T[:3, :3] @ np.asarray(tip_in_stylus, dtype=float) + T[:3, 3]


class TrackerCalibrationSession:
    def __init__(self, sphere_ids, sphere_centres_fg, tip_in_stylus):
        self.ids = list(sphere_ids)
        self.fg = np.asarray(sphere_centres_fg, dtype=float).reshape(-1, 3)
        if len(self.ids) != len(self.fg):
            raise ValueError("one FG centre per sphere id is needed")
        self.tip = np.asarray(tip_in_stylus, dtype=float)
        self.points = {}

    def next_sphere(self):
        """The id of the next sphere to touch (protocol order), None when all are collected."""
        for i in self.ids:
            if i not in self.points:
                return i
        return None

    def collect(self, stylus_to_tracker, sphere_id=None):
        """Record the tip for `sphere_id` (default: the next one); returns the id."""
        sphere_id = self.next_sphere() if sphere_id is None else sphere_id
        if sphere_id not in self.ids:
            raise ValueError("no sphere %r in the pyramid" % (sphere_id,))
        self.points[sphere_id] = tip_in_tracker(stylus_to_tracker, self.tip)
        return sphere_id

    def undo(self, sphere_id):
        self.points.pop(sphere_id, None)

    def progress_text(self):
        n = len(self.points)
        nxt = self.next_sphere()
        return "%d of %d spheres collected" % (n, len(self.ids)) + ("" if nxt is None else "; next: sphere %d" % nxt)

    def calibrate(self, engine, numpy_to_points):
        """Fit T_MT^FG with the collected pairs (at least 3). Returns (TrackerToFG 4 x 4, FRE mm,
        flags). CalibrationError with the engine's message when it refuses."""
        ids = [i for i in self.ids if i in self.points]
        mt_points = np.array([self.points[i] for i in ids])
        fg_points = np.array([self.fg[self.ids.index(i)] for i in ids])
        c = engine.vtkMTFNTrackerCalibration()
        c.SetTrackerPoints(numpy_to_points(mt_points))
        c.SetFGPoints(numpy_to_points(fg_points))
        try:
            ok = c.Calibrate()
        except Exception as e:  # the checked classes raise
            raise CalibrationError(str(e)) from e
        if not ok or c.GetLastErrorKind():
            raise CalibrationError(c.GetLastErrorMessage())
        m = c.GetTrackerToFG()
        T = np.array([[m.GetElement(r, k) for k in range(4)] for r in range(4)])
        try:
            from vtkmodules.vtkCommonCore import vtkStringArray
        except ImportError:  # Slicer: vtk is the package
            from vtk import vtkStringArray
        flags = vtkStringArray()
        c.GetFlags(flags)
        return T, c.GetFREMm(), [flags.GetValue(i) for i in range(flags.GetNumberOfValues())]
