"""vtkMTFNRegistration on a simulated image (`mtfn simulate`, quantum noise, no frame): from a
start a few mm and degrees off, the registered pose is within a millimetre of the truth in
the detector plane (mPD), and the cost falls; errors arrive as exceptions."""
import os
import tempfile

import numpy as np
from vtkmodules.util.misc import calldata_type
from vtkmodules.vtkCommonCore import VTK_DOUBLE, vtkCommand, vtkPoints
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkCommonMath import vtkMatrix4x4

import mtfluoronav as mt
from mtfn_test_support import TempDirTestCase, rotation, run_cli, run_tests


def spine_ct(path):
    """A water torso with a column of bone blocks of different sizes and an offset sphere, so
    that no rotation or shift leaves the picture unchanged; 3 mm voxels."""
    k, j, i = np.meshgrid(np.arange(50), np.arange(60), np.arange(80), indexing="ij")
    hu = np.full(i.shape, -1000.0, dtype=np.float32)
    hu[((i - 39.5) / 36.0) ** 2 + ((j - 29.5) / 26.0) ** 2 <= 1] = 30
    for n, kc in enumerate(range(6, 48, 9)):
        half = 3 + (n % 3)
        hu[(abs(i - 40 - n) <= half + 1) & (abs(j - 38) <= half) & (abs(k - kc) <= 3)] = 700 + 100 * n
    hu[(i - 22) ** 2 + (j - 24) ** 2 + (k - 30) ** 2 <= 25] = 1100
    mt.vtkMTFNImageIO().WriteVolume(mt.numpy_to_image(hu, (3, 3, 3), (-118, -88, -73)), path, True)


class RegistrationTest(TempDirTestCase):
    @classmethod
    def setUpClass(cls):
        cls._case_tmp = tempfile.TemporaryDirectory(prefix="mtfn-py-reg-")
        tmp = cls._case_tmp.name
        ct = os.path.join(tmp, "ct.mha")
        spine_ct(ct)
        cls.case = os.path.join(tmp, "case")
        run_cli("simulate", "--ct", ct, "-o", cls.case, "--no-frame", "--domain", "line_integral", "--width", "512",
                "--height", "512", "--pixel-spacing", "0.58", "--primary", "10", "--n-targets", "8", "--seed", "5",
                "--threads", "2")

    @classmethod
    def tearDownClass(cls):
        cls._case_tmp.cleanup()

    def setUp(self):
        super().setUp()
        reader = mt.vtkMTFNCaseReader()
        reader.ReadCase(self.case)
        self.fixed, self.ct, self.camera = vtkImageData(), vtkImageData(), mt.vtkMTFNCArmCamera()
        reader.GetFluoro(self.fixed)
        reader.ReadCT(self.ct)
        reader.GetCamera(self.camera)
        self.truth = vtkMatrix4x4()
        reader.GetTruthPatientToSource(self.truth)
        self.targets = vtkPoints()
        reader.GetTargets(self.targets)
        # The start: 1.5 deg and (3, -2, 5) mm off, about the truth's CT centre in Source.
        T = mt.matrix_to_numpy(self.truth)
        c = T[:3, :3] @ np.array([0.0, 1.0, 2.0]) + T[:3, 3]
        R = rotation((1, 0.5, 0.2), np.radians(1.5))
        start = np.eye(4)
        start[:3, :3] = R @ T[:3, :3]
        start[:3, 3] = R @ (T[:3, 3] - c) + c + np.array([3.0, -2.0, 5.0])
        self.start = mt.numpy_to_matrix(start)

    def registration(self):
        r = mt.vtkMTFNRegistration()
        r.SetFixedImage(self.fixed)
        r.SetCTImage(self.ct)
        r.SetCamera(self.camera)
        r.SetInitialPatientToSource(self.start)
        r.SetNumberOfThreads(2)
        return r

    def test_registers_to_the_truth(self):
        metrics = mt.vtkMTFNMetrics()
        metrics.SetTargets(self.targets)
        metrics.SetCamera(self.camera)
        self.assertGreater(metrics.MeanProjectionDistance(self.truth, self.start), 3.0)
        r = self.registration()
        self.assertTrue(r.Run())
        self.assertLess(metrics.MeanProjectionDistance(self.truth, r.GetPatientToSource()), 1.0)
        self.assertLess(r.GetCost(), r.GetInitialCost())
        self.assertGreater(r.GetCoarseEvaluations(), 0)
        self.assertGreater(r.GetFineEvaluations(), 0)
        # The result's cost is no worse than the truth's at the fine level, give or take the noise.
        self.assertLess(r.GetCost(), r.CostAt(self.truth, 1) + 0.02)
        # The same seed gives the same result (the level volumes are kept between calls).
        first = mt.matrix_to_numpy(r.GetPatientToSource())
        r.Run()
        np.testing.assert_array_equal(mt.matrix_to_numpy(r.GetPatientToSource()), first)

    def test_progress_observer_and_cancel(self):
        reports = []

        @calldata_type(VTK_DOUBLE)  # the fraction comes as call data to observers that declare it
        def on_progress(caller, event, fraction):
            reports.append((fraction, caller.GetProgressStage(), caller.GetProgressEvaluations()))

        r = self.registration()
        r.AddObserver(vtkCommand.ProgressEvent, on_progress)
        self.assertTrue(r.Run())
        self.assertGreater(len(reports), 10)
        fractions = [f for f, _, _ in reports]
        self.assertEqual(fractions, sorted(fractions))  # never decreasing
        self.assertGreaterEqual(min(fractions), 0.0)
        self.assertAlmostEqual(fractions[-1], 1.0)
        self.assertEqual(sorted({stage for _, stage, _ in reports}), ["coarse", "fine"])
        self.assertFalse(r.GetCancelled())
        full_evaluations = r.GetEvaluations()
        result = mt.matrix_to_numpy(r.GetPatientToSource())

        # Cancelled from the observer a little into the coarse stage: no result, no error.
        cancelling = self.registration()
        seen = []

        @calldata_type(VTK_DOUBLE)
        def cancel_early(caller, event, fraction):
            seen.append((fraction, caller.GetProgressEvaluations()))
            if caller.GetProgressEvaluations() >= 50:
                caller.Cancel()

        cancelling.AddObserver(vtkCommand.ProgressEvent, cancel_early)
        self.assertFalse(cancelling.Run())
        self.assertTrue(cancelling.GetCancelled())
        self.assertEqual(cancelling.GetLastErrorKind(), 0)
        self.assertLess(seen[-1][0], 0.5)
        self.assertLess(seen[-1][1], full_evaluations / 2)
        # The object stays usable: the next run completes with the same result.
        cancelling.RemoveAllObservers()
        self.assertTrue(cancelling.Run())
        self.assertFalse(cancelling.GetCancelled())
        np.testing.assert_array_equal(mt.matrix_to_numpy(cancelling.GetPatientToSource()), result)

    def test_errors(self):
        r = self.registration()
        r.SetFixedImage(mt.numpy_to_image(np.zeros((10, 10), dtype=np.float32)))
        with self.assertRaises(mt.InputError):
            r.Run()
        r = self.registration()
        bad = mt.matrix_to_numpy(self.start)
        bad[0, 0] *= 1.1
        r.SetInitialPatientToSource(mt.numpy_to_matrix(bad))
        with self.assertRaises(mt.InputError) as e:
            r.Run()
        self.assertIn("rigid", str(e.exception))
        r = self.registration()
        r.SetSOD(5000)
        with self.assertRaises(mt.InputError) as e:
            r.Run()
        self.assertIn("SOD", str(e.exception))


if __name__ == "__main__":
    run_tests()
