"""Live navigation for the panel, Slicer-free: configure a vtkMTFNNavigationSession (the
engine's session, slicer.vtkMTFNNavigationSession in Slicer, mtfluoronav's in plain Python),
feed it what the panel receives, and turn its state into what the views show: the needle in
RAS, the overlay on the fluoro image, the slice views' SliceToRAS, the FG -> Patient transform
of the hierarchy and the flags in plain words.

Frames as in frames.py (Docs/Conventions.md): the session works in Patient = CT LPS; Slicer's
RAS appears only here, at the boundary (S = diag(-1, -1, 1, 1)). Nothing here imports slicer,
qt or ctk (Testing/Python/TestNavigationSession.py runs it against a live session).
"""
from dataclasses import dataclass, field

import numpy as np
from vtkmodules.vtkCommonCore import vtkStringArray
from vtkmodules.vtkCommonMath import vtkMatrix4x4

from . import flags as flagwords
from . import frames

PLANES = ("axial", "sagittal", "coronal", "needle")
# The slice views of Slicer's conventional layout that follow the tip, by plane.
SLICE_VIEWS = {"axial": "Red", "sagittal": "Yellow", "coronal": "Green"}


class NavigationError(RuntimeError):
    """The session refused an input or a configuration (the engine's message)."""


def array_from_matrix(m):
    return np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])


def matrix_from_array(a):
    m = vtkMatrix4x4()
    m.DeepCopy(np.asarray(a, dtype=float).ravel().tolist())
    return m


def _check(obj, ok=True):
    """The engine's classes report errors on the object (no C++ exception reaches Python)."""
    if not ok or obj.GetLastErrorKind():
        message = obj.GetLastErrorMessage()
        obj.ClearLastError()
        raise NavigationError(message)


def configure(session, camera, frame, tracker_to_fg, patient_to_fg=None, tip_in_tool=(0.0, 0.0, 0.0),
              shaft_in_tool=None, target_lps=None, ct_image=None, ijk_to_lps=None, monitor_i0=255.0,
              monitor_gamma=1.0):
    """Set a session's configuration and start it. Matrices as numpy 4 x 4 (TrackerToFG =
    T_MT^FG; patient_to_fg = T_Patient^FG, init.json's, the patient pose until a registration
    says otherwise). shaft_in_tool defaults to 50 mm up the needle from the tip along +z of the
    tool (Plus needles point along -z). With ct_image (HU; ijk_to_lps where the image carries no
    geometry of its own, as Slicer's volumes) each shot is registered to the CT."""
    tip = np.asarray(tip_in_tool, dtype=float)
    shaft = tip + [0.0, 0.0, 50.0] if shaft_in_tool is None else np.asarray(shaft_in_tool, dtype=float)
    session.SetCamera(camera)
    session.SetFrame(frame)
    session.SetTrackerToFG(matrix_from_array(tracker_to_fg))
    session.SetInitialPatientToFG(matrix_from_array(np.eye(4) if patient_to_fg is None else patient_to_fg))
    session.SetTipInTool(*tip)
    session.SetShaftInTool(*shaft)
    if target_lps is None:
        session.RemoveTarget()
    else:
        session.SetTarget(*np.asarray(target_lps, dtype=float))
    session.SetCTImage(ct_image)
    session.SetIJKToLPSMatrix(None if ijk_to_lps is None else matrix_from_array(ijk_to_lps))
    session.SetMonitorI0(float(monitor_i0))
    session.SetMonitorGamma(float(monitor_gamma))
    _check(session, session.Start())
    return session


def slice_to_ras(plane_to_patient):
    """A reslice plane (columns u, v, normal, origin in LPS, v pointing down the image) as a
    slice node's SliceToRAS: screen x = u, screen y (up) = -v, normal x * y, origin; in RAS."""
    M = np.asarray(plane_to_patient, dtype=float)
    u, v, origin = frames.S[:3, :3] @ M[:3, 0], frames.S[:3, :3] @ M[:3, 1], frames.S[:3, :3] @ M[:3, 3]
    out = np.eye(4)
    out[:3, 0] = u
    out[:3, 1] = -v
    out[:3, 2] = np.cross(u, -v)
    out[:3, 3] = origin
    return out


@dataclass
class NavigationView:
    """What the panel shows for the session's latest state."""
    have_tool: bool = False
    have_calibration: bool = False
    shot: int = -1
    tool_to_patient: np.ndarray = None  # T_Tool^Patient, LPS (Eq. 2)
    tool_to_ras: np.ndarray = None      # the same into Slicer's RAS: S T_Tool^Patient
    tip_lps: np.ndarray = None
    tip_ras: np.ndarray = None
    target_distance_mm: float = None
    overlay_tip_px: np.ndarray = None   # Eq. 1, (u, v) of the fluoro image
    overlay_shaft_px: np.ndarray = None
    overlay_in_front: bool = False
    slice_to_ras: dict = field(default_factory=dict)  # plane name -> SliceToRAS
    fg_to_patient_ras: np.ndarray = None  # the hierarchy's top, from the shot in use
    flags: list = field(default_factory=list)

    def flag_lines(self):
        return flagwords.lines(self.flags)

    def status_text(self):
        """One line for the panel: where the tip is and how far from the target."""
        if not self.have_tool:
            return "Waiting for the tracked tool."
        if not self.have_calibration:
            return "Waiting for an X-ray shot."
        text = "Shot %d: tip at (%.1f, %.1f, %.1f) mm RAS" % ((self.shot,) + tuple(self.tip_ras))
        if self.target_distance_mm is not None:
            text += ", %.1f mm from the target" % self.target_distance_mm
        return text + "."


def view_of(session):
    """The session's latest state (as of its last AddToolSample, Update() or feed Poll())."""
    v = NavigationView(have_tool=bool(session.GetHaveTool()), have_calibration=bool(session.GetHaveCalibration()),
                       shot=session.GetShotIndex())
    names = vtkStringArray()
    session.GetFlags(names)
    v.flags = [names.GetValue(i) for i in range(names.GetNumberOfValues())]
    if not v.have_calibration:
        return v
    v.tool_to_patient = array_from_matrix(session.GetToolToPatient())
    v.tool_to_ras = frames.S @ v.tool_to_patient
    v.tip_lps = np.array(session.GetTip())
    v.tip_ras = frames.S[:3, :3] @ v.tip_lps
    v.target_distance_mm = session.GetTargetDistance() if session.GetHasTargetDistance() else None
    v.overlay_tip_px = np.array(session.GetOverlayTip())
    v.overlay_shaft_px = np.array(session.GetOverlayShaft())
    v.overlay_in_front = bool(session.GetOverlayInFront())
    m = vtkMatrix4x4()
    for i in range(session.GetNumberOfReslicePlanes()):
        if session.GetReslicePlaneToPatient(i, m):
            v.slice_to_ras[session.GetReslicePlaneName(i)] = slice_to_ras(array_from_matrix(m))
    for i in reversed(range(session.GetNumberOfShotReports())):
        if session.GetShotReportIndex(i) == v.shot and session.GetShotReportPoseOk(i):
            fg, patient = vtkMatrix4x4(), vtkMatrix4x4()
            session.GetShotReportFGToSource(i, fg)
            session.GetShotReportPatientToSource(i, patient)
            v.fg_to_patient_ras = frames.S @ frames.fg_to_patient(array_from_matrix(fg), array_from_matrix(patient))
            break
    return v


class SessionFeeder:
    """Hands the panel's samples to a started session: the tool and reference transforms as
    numpy ToolToTracker (mm) with their status, the monitor image as vtkImageData. Times are
    the sender's (s) where known, else any one monotonic clock for all three."""

    def __init__(self, session):
        self.session = session

    def tool(self, tool_to_tracker, time_s, status="OK"):
        _check(self.session, self.session.AddToolSample(matrix_from_array(tool_to_tracker), status or "", time_s))

    def reference(self, reference_to_tracker, time_s, status="OK"):
        _check(self.session,
               self.session.AddReferenceSample(matrix_from_array(reference_to_tracker), status or "", time_s))

    def frame(self, image, time_s):
        """True when the frame is a new shot (the session then computes its pose)."""
        _check(self.session, self.session.AddMonitorFrame(image, time_s))
        return bool(self.session.GetLastFrameWasNewShot())

    def update(self):
        _check(self.session, self.session.Update())
        return view_of(self.session)
