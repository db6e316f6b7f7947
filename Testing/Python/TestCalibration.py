"""vtkMTFNTrackerCalibration and vtkMTFNPivotCalibration: round trips through known
transforms with tracker-like noise, and the engine's refusals as exceptions; vtkMTFNMetrics
against closed forms."""
import numpy as np
from vtkmodules.vtkCommonCore import vtkDoubleArray, vtkIntArray, vtkPoints, vtkStringArray

import mtfluoronav as mt
from mtfn_test_support import TempDirTestCase, rotation, run_tests


def rigid(R, t):
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def angle_deg(R):
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


class TrackerCalibrationTest(TempDirTestCase):
    def setUp(self):
        super().setUp()
        rng = np.random.default_rng(7)
        # 13 sphere centres spread like the pyramid's (FG, mm) and a tracker placed 300 mm away.
        self.fg = np.column_stack([rng.uniform(-60, 60, 13), rng.uniform(-60, 60, 13), rng.uniform(0, 60, 13)])
        self.trackerToFG = rigid(rotation((0.3, -0.5, 0.8), 1.1), (120.0, -310.0, 45.0))
        fgToTracker = np.linalg.inv(self.trackerToFG)
        self.mt = (fgToTracker[:3, :3] @ self.fg.T).T + fgToTracker[:3, 3] + rng.normal(0, 0.1, self.fg.shape)

    def calibrate(self, mt_points, fg_points, ids=None):
        c = mt.vtkMTFNTrackerCalibration()
        c.SetTrackerPoints(mt.numpy_to_points(mt_points))
        c.SetFGPoints(mt.numpy_to_points(fg_points))
        if ids is not None:
            a = vtkIntArray()
            for i in ids:
                a.InsertNextValue(i)
            c.SetPointIds(a)
        c.Calibrate()
        return c

    def test_round_trip(self):
        c = self.calibrate(self.mt, self.fg)
        T = mt.matrix_to_numpy(c.GetTrackerToFG())
        self.assertLess(angle_deg(T[:3, :3] @ self.trackerToFG[:3, :3].T), 0.2)
        self.assertLess(np.linalg.norm(T[:3, 3] - self.trackerToFG[:3, 3]), 0.5)
        # FRE of 0.1 mm noise per axis over 13 points, 6 parameters fitted: about 0.14 mm.
        self.assertGreater(c.GetFREMm(), 0.05)
        self.assertLess(c.GetFREMm(), 0.3)
        residuals = vtkDoubleArray()
        c.GetResiduals(residuals)
        self.assertEqual(residuals.GetNumberOfTuples(), 13)
        flags = vtkStringArray()
        c.GetFlags(flags)
        self.assertEqual(flags.GetNumberOfValues(), 0)

    def test_swapped_points_are_named(self):
        swapped = self.mt.copy()
        swapped[[3, 8]] = swapped[[8, 3]]
        with self.assertRaises(mt.ProcessingError) as e:
            self.calibrate(swapped, self.fg, ids=range(101, 114))
        self.assertTrue("104" in str(e.exception) or "109" in str(e.exception), str(e.exception))

    def test_too_few_points(self):
        with self.assertRaises(mt.InputError):
            self.calibrate(self.mt[:2], self.fg[:2])
        with self.assertRaises(mt.InputError):
            self.calibrate(self.mt, self.fg[:12])


class PivotCalibrationTest(TempDirTestCase):
    tip = np.array([2.0, -1.5, 160.0])      # r, tool frame (mm)
    pivot = np.array([35.0, -20.0, -480.0])  # p, tracker frame (mm)

    def poses(self, n, spread_rad, axes=None, seed=5):
        rng = np.random.default_rng(seed)
        out = []
        for k in range(n):
            axis = rng.normal(size=3) if axes is None else axes[k % len(axes)]
            R = rotation(axis, rng.uniform(-spread_rad, spread_rad)) @ rotation((1, 0, 0), np.pi)
            t = self.pivot - R @ self.tip + rng.normal(0, 0.15, 3)
            out.append(rigid(R, t))
        return out

    def calibrate(self, poses):
        c = mt.vtkMTFNPivotCalibration()
        for T in poses:
            c.AddToolToTracker(mt.numpy_to_matrix(T))
        c.Calibrate()
        return c

    def test_round_trip(self):
        c = self.calibrate(self.poses(60, np.radians(30)))
        self.assertEqual(c.GetNumberOfPoses(), 60)
        np.testing.assert_allclose(c.GetTipInTool(), self.tip, atol=0.3)
        np.testing.assert_allclose(c.GetPivotInTracker(), self.pivot, atol=0.3)
        # The tip frame: translation r, +z along r.
        T = mt.matrix_to_numpy(c.GetTipToTool())
        np.testing.assert_allclose(T[:3, 3], c.GetTipInTool(), atol=1e-9)
        np.testing.assert_allclose(T[:3, 2], np.asarray(c.GetTipInTool()) / np.linalg.norm(c.GetTipInTool()), atol=1e-9)
        self.assertLess(c.GetRMSErrorMm(), 0.5)
        self.assertGreater(c.GetRotationSpreadDeg(), 15)

    def test_refusals(self):
        with self.assertRaises(mt.InputError) as e:
            self.calibrate(self.poses(5, np.radians(30)))
        self.assertIn("5", str(e.exception))
        # Pivoting about one axis only leaves the tip unobservable along it.
        with self.assertRaises(mt.ProcessingError):
            self.calibrate(self.poses(40, np.radians(30), axes=[(0, 1, 0)]))
        c = mt.vtkMTFNPivotCalibration()
        bad = mt.numpy_to_matrix(np.eye(4))
        bad.SetElement(0, 3, float("nan"))
        with self.assertRaises(mt.InputError):
            c.AddToolToTracker(bad)
        self.assertEqual(c.GetNumberOfPoses(), 0)


class MetricsTest(TempDirTestCase):
    def test_closed_forms(self):
        m = mt.vtkMTFNMetrics()
        targets = np.array([[10.0, 0, 0], [0, 20.0, 5.0], [-15.0, 4.0, 30.0]])
        m.SetTargets(mt.numpy_to_points(targets))
        truth = rigid(np.eye(3), (0, 0, 800.0))
        shifted = rigid(np.eye(3), (1.0, 2.0, 802.0))
        self.assertAlmostEqual(m.MeanTargetRegistrationError(mt.numpy_to_matrix(truth), mt.numpy_to_matrix(shifted)),
                               np.sqrt(9.0), places=9)
        turned = rigid(rotation((0, 0, 1), np.radians(2.0)), (3.0, 4.0, 800.0))
        self.assertAlmostEqual(m.RotationErrorDeg(mt.numpy_to_matrix(truth), mt.numpy_to_matrix(turned)), 2.0, places=9)
        self.assertAlmostEqual(m.TranslationErrorMm(mt.numpy_to_matrix(truth), mt.numpy_to_matrix(turned)), 5.0, places=9)
        # mPD of a shift along the principal ray through a target on it is 0 for that target;
        # for an in-plane shift of 1 mm at depth 800 the detector-plane distance is SID/800 mm.
        cam = mt.vtkMTFNCArmCamera()
        cam.SetImageSize(100, 100)
        cam.SetPixelSpacing(0.5, 0.5)
        cam.SetSID(1000)
        m.SetCamera(cam)
        m.SetTargets(mt.numpy_to_points([[0.0, 0.0, 0.0]]))
        lateral = rigid(np.eye(3), (1.0, 0, 800.0))
        self.assertAlmostEqual(m.MeanProjectionDistance(mt.numpy_to_matrix(truth), mt.numpy_to_matrix(lateral)),
                               1000.0 / 800.0, places=9)
        # mRPD is insensitive to depth.
        deeper = rigid(np.eye(3), (0, 0, 850.0))
        self.assertAlmostEqual(m.MeanReprojectionDistance(mt.numpy_to_matrix(truth), mt.numpy_to_matrix(deeper)), 0.0,
                               places=9)

    def test_errors(self):
        m = mt.vtkMTFNMetrics()
        m.SetTargets(vtkPoints())
        with self.assertRaises(mt.InputError):
            m.MeanTargetRegistrationError(mt.numpy_to_matrix(np.eye(4)), mt.numpy_to_matrix(np.eye(4)))
        m.SetTargets(mt.numpy_to_points([[0.0, 0.0, 0.0]]))
        with self.assertRaises(mt.InputError) as e:
            m.MeanProjectionDistance(mt.numpy_to_matrix(np.eye(4)), mt.numpy_to_matrix(np.eye(4)))
        self.assertIn("Camera", str(e.exception))


if __name__ == "__main__":
    run_tests()
