"""The scripted module's Slicer-free part (MTFluoroNav/MTFluoroNavLib): transform chains
against their definitions and the engine's camera, RAS conversion, device names, the flags'
plain words (one for every flag the engine can raise), the tracker-calibration session
through the engine, the workflow's next step; and the module's Python byte-compiles."""
import glob
import os
import py_compile
import re
import sys

import numpy as np

import mtfluoronav as mt
from mtfn_test_support import SOURCE_DIR, TempDirTestCase, rotation, run_tests

sys.path.insert(0, os.path.join(SOURCE_DIR, "MTFluoroNav"))
from MTFluoroNavLib import calibration, devices, flags, frames, workflow  # noqa: E402


def rigid(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


class FramesTest(TempDirTestCase):
    def setUp(self):
        super().setUp()
        self.tool_to_tracker = rigid(rotation((1, 2, 0.5), 0.7), (10, -40, -300))
        self.tracker_to_fg = rigid(rotation((0.2, -1, 0.3), 1.2), (150, 20, 80))
        self.fg_to_source = rigid(rotation((1, 0, 0), np.pi) @ rotation((0, 1, 0), 0.2), (5, -10, 430))
        self.patient_to_source = rigid(rotation((0.3, 0.1, 1), 2.0), (-20, 30, 600))

    def test_chain(self):
        p = np.array([1.0, 2.0, 150.0])  # a point of the tool
        expected = np.linalg.inv(self.patient_to_source) @ self.fg_to_source @ self.tracker_to_fg @ \
            self.tool_to_tracker @ np.append(p, 1)
        T = frames.tool_to_patient(self.tool_to_tracker, self.tracker_to_fg, self.fg_to_source, self.patient_to_source)
        np.testing.assert_allclose(T @ np.append(p, 1), expected, atol=1e-9)
        np.testing.assert_allclose(frames.invert_rigid(T) @ T, np.eye(4), atol=1e-12)
        # The hierarchy's product (Tool -> Tracker -> FG -> Patient RAS) is the chain in RAS.
        h = frames.hierarchy_matrices(self.tracker_to_fg, self.fg_to_source, self.patient_to_source)
        ras = h["FGToPatientRAS"] @ h["TrackerToFG"] @ self.tool_to_tracker @ np.append(p, 1)
        np.testing.assert_allclose(ras, frames.S @ expected, atol=1e-9)

    def test_ras(self):
        # A patient-space transform conjugated: the same motion seen in RAS.
        T = rigid(rotation((0, 0, 1), 0.3), (5, 6, 7))
        p_lps = np.array([10.0, -20.0, 30.0, 1.0])
        np.testing.assert_allclose(frames.lps_to_ras(T) @ (frames.S @ p_lps), frames.S @ (T @ p_lps), atol=1e-12)
        ijk_to_ras = np.diag([-0.8, -0.8, 2.0, 1.0])
        np.testing.assert_allclose(frames.ijk_to_lps(ijk_to_ras)[:3, :3], np.diag([0.8, 0.8, 2.0]))

    def test_projection_matches_the_engine_camera(self):
        cam = mt.vtkMTFNCArmCamera()
        cam.SetImageSize(1017, 1017)
        cam.SetPixelSpacing(0.29, 0.29)
        cam.SetSID(1000)
        Pm = mt.numpy_to_matrix(np.eye(4))
        cam.GetProjectionMatrix(mt.numpy_to_matrix(self.fg_to_source), Pm)
        P = mt.matrix_to_numpy(Pm)[:3]
        p_fg = np.array([[10.0, -20.0, 30.0], [0.0, 0.0, 0.0]])
        for p, uv_p in zip(p_fg, frames.project(P, p_fg)):
            uv = [0.0, 0.0]
            cam.ProjectPoint(mt.numpy_to_matrix(self.fg_to_source), p, uv)
            np.testing.assert_allclose(uv_p, uv, atol=1e-6)
        ras = frames.pixels_to_ras(np.diag([-0.29, -0.29, 1.0, 1.0]), [[100.0, 50.0]])
        np.testing.assert_allclose(ras[0], [-29.0, -14.5, 0.0])
        with self.assertRaises(ValueError):
            frames.project(P, [[0.0, 0.0, 1000.0]])  # behind the focal spot (FG z points at the source here)

    def test_engine_roadmap(self):
        # vtkMTFNToolProjection (what the panel draws in 2D navigation) against the chain
        # u ~ P T_MT^FG T_Tool^MT x_tool written out here.
        cam = mt.vtkMTFNCArmCamera()
        cam.SetImageSize(400, 300)
        cam.SetPixelSpacing(0.5, 0.5)
        cam.SetSID(1000)
        Pm = mt.numpy_to_matrix(np.eye(4))
        cam.GetProjectionMatrix(mt.numpy_to_matrix(self.fg_to_source), Pm)
        tip = np.array([0.0, 0.0, 150.0])
        # The tool placed so that its tip is at (0, 0, -20) in FG: in the picture.
        self.tool_to_tracker = np.linalg.inv(self.tracker_to_fg) @ rigid(np.eye(3), (0.0, 0.0, -170.0))
        proj = mt.vtkMTFNToolProjection()
        proj.SetProjectionMatrix(Pm)
        proj.SetTrackerToFG(mt.numpy_to_matrix(self.tracker_to_fg))
        proj.SetToolToTracker(mt.numpy_to_matrix(self.tool_to_tracker))
        proj.SetTipInTool(*tip)
        proj.SetShaftInTool(0.0, 0.0, 100.0)
        proj.Project()
        chain = mt.matrix_to_numpy(Pm)[:3] @ self.tracker_to_fg @ self.tool_to_tracker
        for got, x in ((proj.GetTip(), tip), (proj.GetShaft(), [0.0, 0.0, 100.0])):
            h = chain @ np.append(x, 1.0)
            np.testing.assert_allclose(got, h[:2] / h[2], atol=1e-9)
        self.assertTrue(proj.GetInFront())
        # The roadmap error against a tool 2 mm off in the tracker: the tip distance in
        # detector-plane mm is the pixel distance times the spacing.
        moved = self.tool_to_tracker.copy()
        moved[:3, 3] += [2.0, 0.0, 0.0]
        truth = mt.vtkMTFNToolProjection()
        truth.SetProjectionMatrix(Pm)
        truth.SetTrackerToFG(mt.numpy_to_matrix(self.tracker_to_fg))
        truth.SetToolToTracker(mt.numpy_to_matrix(moved))
        truth.SetTipInTool(*tip)
        truth.SetShaftInTool(0.0, 0.0, 100.0)
        truth.Project()
        proj.ComputeRoadmapError(truth, 0.5, 0.5)
        self.assertAlmostEqual(proj.GetTipDistanceMm(),
                               0.5 * np.linalg.norm(np.subtract(proj.GetTip(), truth.GetTip())), places=9)
        self.assertGreater(proj.GetTipDistanceMm(), 0.5)
        # The picture: an RGB image of the shot's size with the needle in colour.
        from vtkmodules.vtkCommonDataModel import vtkImageData
        shot = mt.numpy_to_image(np.random.default_rng(1).uniform(0, 3, (300, 400)).astype(np.float32))
        picture = vtkImageData()
        proj.DrawRoadmap(shot, picture)
        self.assertEqual(picture.GetDimensions(), (400, 300, 1))
        from vtkmodules.util.numpy_support import vtk_to_numpy
        a = vtk_to_numpy(picture.GetPointData().GetScalars()).reshape(300, 400, 3).astype(int)
        coloured = np.abs(a[..., 0] - a[..., 1]) + np.abs(a[..., 1] - a[..., 2]) > 30
        self.assertGreater(coloured.sum(), 20)


class DevicesTest(TempDirTestCase):
    def test_names(self):
        self.assertEqual(devices.split_transform_name("NeedleToTracker"), ("Needle", "Tracker"))
        self.assertEqual(devices.split_transform_name("StylusTipToStylus"), ("StylusTip", "Stylus"))
        self.assertIsNone(devices.split_transform_name("Image_Reference"))
        self.assertIsNone(devices.split_transform_name("Tracker"))
        self.assertEqual(devices.transform_name("Needle", "Tracker"), "NeedleToTracker")
        with self.assertRaises(ValueError):
            devices.transform_name("NeedleToX", "Tracker")
        self.assertEqual(devices.tools_to_tracker(["NeedleToTracker", "StylusToTracker", "StylusTipToStylus",
                                                   "Image_Reference"]),
                         {"Needle": "NeedleToTracker", "Stylus": "StylusToTracker"})
        self.assertEqual(devices.reuse_or_create(["Image_Reference", "CT"], ["Image_Reference", "NeedleToTracker"]),
                         (["Image_Reference"], ["NeedleToTracker"]))


class FlagsTest(TempDirTestCase):
    def test_every_engine_flag_has_plain_words(self):
        # Flags the engine pushes into a `flags` list anywhere in Logic/ (directly or by addFlag).
        found = set()
        for path in glob.glob(os.path.join(SOURCE_DIR, "Logic", "**", "*.cxx"), recursive=True):
            with open(path, errors="replace") as f:
                text = f.read()
            found |= set(re.findall(r'flags\.(?:push_back|emplace_back)\("([a-z0-9_]+)"\)', text))
            # the navigation session's helper: addFlag(<list>, "name")
            found |= set(re.findall(r'addFlag\([^,()]+,\s*"([a-z0-9_]+)"\)', text))
        self.assertGreaterEqual(len(found), 5)
        missing = sorted(found - set(flags.FLAGS))
        self.assertEqual(missing, [], "add a plain-words entry to MTFluoroNav/MTFluoroNavLib/flags.py")
        # The user guide's table lists every flag with the panel's words.
        with open(os.path.join(SOURCE_DIR, "Docs", "UserGuide.md")) as f:
            guide = f.read()
        for name, (what, todo) in flags.FLAGS.items():
            self.assertIn("| `%s` | %s | %s |" % (name, what, todo), guide, "Docs/UserGuide.md's flag table")
        what, todo = flags.describe("sid_mismatch")
        self.assertIn("SID", todo)
        self.assertIn("unheard_of", flags.describe("unheard_of")[0])


class CalibrationSessionTest(TempDirTestCase):
    def test_session_through_the_engine(self):
        rng = np.random.default_rng(3)
        fg = np.column_stack([rng.uniform(-50, 50, 13), rng.uniform(-50, 50, 13), rng.uniform(0, 50, 13)])
        tracker_to_fg = rigid(rotation((0.4, 0.1, -0.9), 0.8), (100.0, -250.0, 30.0))
        tip = np.array([0.0, 0.0, 140.0])
        s = calibration.TrackerCalibrationSession(range(1, 14), fg, tip)
        self.assertEqual(s.next_sphere(), 1)
        fg_to_tracker = np.linalg.inv(tracker_to_fg)
        for n in range(13):
            q = fg_to_tracker[:3, :3] @ fg[n] + fg_to_tracker[:3, 3] + rng.normal(0, 0.1, 3)
            R = rotation(rng.normal(size=3), 0.5)
            s.collect(rigid(R, q - R @ tip))  # the stylus pose that puts its tip at q
        self.assertIsNone(s.next_sphere())
        self.assertIn("13 of 13", s.progress_text())
        T, fre, fl = s.calibrate(mt, mt.numpy_to_points)
        self.assertLess(np.linalg.norm(T[:3, 3] - tracker_to_fg[:3, 3]), 0.5)
        self.assertLess(fre, 0.3)
        self.assertEqual(fl, [])
        # The plain wrapped classes (what Slicer has) report the same refusal.
        s2 = calibration.TrackerCalibrationSession([1, 2], fg[:2], tip)
        s2.collect(np.eye(4))
        s2.collect(np.eye(4))
        with self.assertRaises(calibration.CalibrationError):
            s2.calibrate(mt.vtkMTFN, mt.numpy_to_points)


class WorkflowTest(TempDirTestCase):
    def test_next_step(self):
        w = workflow.WorkflowState()
        self.assertEqual(w.next_step(), "connect")
        w.connected = w.ct_loaded = True
        self.assertEqual(w.next_step(), "tracker_calibration")
        w.tracker_to_fg_fre_mm = 0.4
        w.pose_flags = ["low_fiducial_count"]
        self.assertEqual(w.next_step(), "registration")
        w.registration_status, w.registration_flags = "flagged", ["registration_suspect"]
        self.assertEqual(w.next_step(), "navigation")
        text = " ".join(w.status_lines())
        self.assertIn("FRE 0.40 mm", text)
        self.assertIn("Few frame fiducials", text)
        self.assertIn("wrong position", text)


class ByteCompileTest(TempDirTestCase):
    def test_module_python_compiles(self):
        files = glob.glob(os.path.join(SOURCE_DIR, "MTFluoroNav", "**", "*.py"), recursive=True)
        self.assertGreaterEqual(len(files), 6)
        for f in files:
            py_compile.compile(f, cfile=os.path.join(self.tmp, "x.pyc"), doraise=True)


if __name__ == "__main__":
    run_tests()
