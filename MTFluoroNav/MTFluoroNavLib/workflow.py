"""The clinician's workflow as a state: what is done, what comes next, in plain words."""
from dataclasses import dataclass, field

from . import flags as flagwords

STEPS = ("connect", "ct", "tracker_calibration", "shot", "registration", "navigation")

NEXT = {
    "connect": "Connect to PlusServer.",
    "ct": "Load or pick the patient CT.",
    "tracker_calibration": "Calibrate the tracker with the pyramid phantom.",
    "shot": "Take a fluoro shot with the mounting frame in view.",
    "registration": "Register the shot to the CT.",
    "navigation": "Navigate.",
}


@dataclass
class WorkflowState:
    connected: bool = False
    ct_loaded: bool = False
    tracker_to_fg_fre_mm: float = None  # None: not calibrated
    pose_flags: list = None             # None: no shot with a pose yet
    registration_status: str = None     # None: not registered
    registration_flags: list = field(default_factory=list)

    def done(self, step):
        return {
            "connect": self.connected,
            "ct": self.ct_loaded,
            "tracker_calibration": self.tracker_to_fg_fre_mm is not None,
            "shot": self.pose_flags is not None,
            "registration": self.registration_status in ("ok", "flagged", "fallback_naive"),
            "navigation": False,
        }[step]

    def next_step(self):
        for s in STEPS:
            if not self.done(s):
                return s
        return "navigation"

    def status_lines(self):
        """What the panel shows: the next step, then every warning in plain words."""
        out = [NEXT[self.next_step()]]
        if self.tracker_to_fg_fre_mm is not None:
            out.append("Tracker calibration FRE %.2f mm." % self.tracker_to_fg_fre_mm)
        out += flagwords.lines(self.pose_flags or [])
        if self.registration_status:
            out.append(flagwords.STATUS.get(self.registration_status, self.registration_status))
        out += flagwords.lines(self.registration_flags)
        return out
