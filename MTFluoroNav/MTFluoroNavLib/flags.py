"""The engine's flags in plain words, with what the user should do. Every flag the engine can
raise has an entry (Testing/Python/TestModuleLogic.py checks that against the engine's sources)."""

FLAGS = {
    # C-arm pose (each shot)
    "low_fiducial_count": ("Few frame fiducials were found in this shot.",
                           "Centre the mounting frame in the field of view, or widen the collimation, and take the shot again."),
    "dlt_unavailable": ("The projection could not be fitted from the fiducials alone (too few, or all in one plane).",
                        "2D navigation uses the nominal C-arm model; take another shot with more of the frame in view."),
    "sid_mismatch": ("The fiducials disagree with the C-arm's source-to-image distance.",
                     "Check the SID read from the C-arm (and the zoom mode's pixel spacing) before navigating."),
    "pose_failed": ("No C-arm pose could be computed from this shot.",
                    "Make sure the mounting frame is in the image and the image is not mirrored; take the shot again."),
    # Registration
    "registration_suspect": ("The fluoro-CT registration may have converged to a wrong position.",
                             "Compare the overlay with the anatomy; restart the registration from a corrected start or take another shot."),
    "fallback_naive": ("The registration started from the C-arm's nominal angles, not from the frame.",
                       "Accuracy is lower than usual; get a shot with the frame in view."),
    # Tracker calibration
    "fre_high": ("The tracker calibration fits the pyramid points poorly (high FRE).",
                 "Collect the points again, holding the stylus tip steady in each divot."),
    "scale_far_from_1": ("The tracker and frame points differ in scale.",
                         "Check the units and the pyramid definition; a point may have been collected on the wrong sphere."),
    # Pivot calibration
    "many_outliers": ("Many tool poses were rejected during pivot calibration.",
                      "Keep the tip in the divot while pivoting and repeat the calibration."),
}

STATUS = {
    "ok": "The result is usable.",
    "flagged": "A result was produced, with warnings: read them before relying on it.",
    "fallback_naive": "A result was produced from the nominal C-arm angles only.",
    "failed": "No result could be produced.",
}


def describe(flag):
    """(what happened, what to do) for a flag; an unknown flag is shown as it is."""
    return FLAGS.get(flag, ("The engine reported '%s'." % flag, "See the log for details."))


def lines(flags):
    """One plain line per flag, for the panel."""
    return ["%s %s" % describe(f) for f in flags]
