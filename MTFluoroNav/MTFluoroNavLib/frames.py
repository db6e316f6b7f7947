"""Frames and transforms of navigation (Docs/Conventions.md), as numpy 4 x 4 arrays.

T_B^A (BToA) maps frame B to frame A. Frames: Tool, MT (Plus's Tracker), FG (the mounting
frame), Patient (CT, LPS), Source (C-arm). Slicer's RAS appears only at the boundary: a
transform whose two frames are patient spaces is conjugated, S T S with S = diag(-1, -1, 1, 1);
in the hierarchy Tool -> Tracker -> FG -> Patient only the top node gets S T_FG^Patient.
"""
import numpy as np

S = np.diag([-1.0, -1.0, 1.0, 1.0])


def _m(T):
    T = np.asarray(T, dtype=float)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError("a finite 4 x 4 matrix is needed (got shape %s)" % (T.shape,))
    return T


def invert_rigid(T):
    T = _m(T)
    R, t = T[:3, :3], T[:3, 3]
    out = np.eye(4)
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ t
    return out


def lps_to_ras(T_lps):
    """A transform between two patient spaces, from LPS to RAS coordinates (S T S)."""
    return S @ _m(T_lps) @ S


def ijk_to_lps(ijk_to_ras):
    """A volume node's IJK-to-RAS matrix as IJK-to-LPS (what the engine's classes take)."""
    return S @ _m(ijk_to_ras)


def fg_to_patient(fg_to_source, patient_to_source):
    """T_FG^Patient = (T_Patient^Source)^-1 T_FG^Source."""
    return invert_rigid(patient_to_source) @ _m(fg_to_source)


def tool_to_patient(tool_to_tracker, tracker_to_fg, fg_to_source, patient_to_source):
    """T_Tool^Patient = (T_Patient^Source)^-1 T_FG^Source T_MT^FG T_Tool^MT (3D navigation)."""
    return fg_to_patient(fg_to_source, patient_to_source) @ _m(tracker_to_fg) @ _m(tool_to_tracker)


def hierarchy_matrices(tracker_to_fg, fg_to_source, patient_to_source):
    """The two matrices the module sets above a tool's transform node (ToolToTracker, from
    Plus, stays as it comes): TrackerToFG (tracker and frame are not patient spaces: not
    conjugated) and FGToPatientRAS = S T_FG^Patient (the top, into Slicer's RAS)."""
    return {"TrackerToFG": _m(tracker_to_fg),
            "FGToPatientRAS": S @ fg_to_patient(fg_to_source, patient_to_source)}


def project(P, points):
    """Pixels (u, v) of points (n x 3, the frame P maps from) through a 3 x 4 projection P."""
    P = np.asarray(P, dtype=float)[:3]
    p = np.atleast_2d(np.asarray(points, dtype=float))
    h = p @ P[:, :3].T + P[:, 3]
    if np.any(h[:, 2] <= 0):
        raise ValueError("a point is at or behind the focal spot")
    return h[:, :2] / h[:, 2:3]


def pixels_to_ras(ijk_to_ras, uv):
    """Points of an image slice (pixel u, v at k = 0) in RAS through its volume's IJK-to-RAS:
    where to draw the overlay in the slice view that shows the fluoro image."""
    uv = np.atleast_2d(np.asarray(uv, dtype=float))
    ijk = np.column_stack([uv, np.zeros(len(uv)), np.ones(len(uv))])
    return (ijk @ _m(ijk_to_ras).T)[:, :3]
