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
    # Monitor input (each grabbed frame)
    "distortion_uncorrected": ('The X-ray image comes from an image intensifier whose distortion is not corrected.',
           'Expect lower accuracy towards the edge of the circular field; prefer a flat-panel C-arm or a distortion-corrected output.'),
    "irregular_field": ('The X-ray region on the monitor does not look like a clean rectangle or circle.',
           'Check the monitor crop (or configure the fluoro rectangle in the monitor layout) before navigating.'),
    "held_last_good": ('A value shown on the C-arm monitor could not be read; the last good reading is used.',
           "Check the SID and angles on the C-arm's display; if they changed, read them off and enter them."),
    "disagrees_with_pose": ('A C-arm angle read from the monitor disagrees with the angle the frame fiducials show; the reading is not used.',
           "Check the angles on the C-arm's display; if the field generator is mounted turned on the table, configure its mounting."),
    # Decomposition (artefact removal)
    "fiducial_inpainted": ('A frame fiducial could not be modelled and was filled in from its surroundings.',
           'No action needed; if it happens on many shots, check that the frame file matches the mounted frame.'),
    "no_fiducials": ('No frame fiducials were found to remove from the image.',
           'Make sure the mounting frame is in the field of view.'),
    "no_coil_traces": ('No field-generator coil traces were found to remove.',
           'No action needed unless coil shadows are visible in the image; then report the C-arm and FG model.'),
    "learned_model": ('The artefacts were removed by the learned model loaded from a file.',
           'No action needed; this tells which method produced the artefact-free image.'),
    # Live navigation
    "no_shot": ('No X-ray shot has been processed yet.',
           'Take a fluoroscopy shot with the mounting frame in view.'),
    "shot_failed": ('The last X-ray shot could not be processed (no C-arm pose).',
           "Navigation continues on the previous shot's calibration; take another shot with the frame in view."),
    "no_tool": ('No position has been received for the tracked tool.',
           "Check that the tool is plugged in, in the field generator's volume, and named as configured in Plus."),
    "stale_tool": ("The tracked tool's position has not been updated for more than half a second.",
           "Bring the tool back into the field generator's volume and check the tracker connection; do not advance the needle meanwhile."),
    "tool_not_ok": ("The tracker reports the tool's position as not valid.",
           'Move metal away from the field generator and keep the tool inside its volume; do not trust the overlay until the flag clears.'),
    "missing_fiducials": ('Too few frame fiducials were found in the new shot; the last good calibration is kept.',
           'Take another shot with more of the mounting frame in view.'),
    "registration_pending": ('The CT registration for the new shot is still running; the previous patient pose is shown.',
           'Wait a moment before relying on the 3D view.'),
    "registration_failed": ('The fluoro-CT registration of the new shot failed; the last good registration is kept.',
           'Take another shot; if it fails again, restart the registration from a corrected start.'),
    "frame_or_patient_moved": ('The mounting frame or the patient seems to have moved since the last shot.',
           'Take a new shot and let the registration finish before navigating on it; check the frame is fixed to the table.'),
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
