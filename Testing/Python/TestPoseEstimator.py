"""vtkMTFNCArmPoseEstimator on a simulated case (`mtfn simulate`): the pose equals the command
line's `mtfn pose` on the same case and is within the engine's own tolerances of the truth;
the case reader, the frame definition and the metrics on the way."""
import json
import os

import numpy as np
from vtkmodules.vtkCommonCore import vtkIntArray, vtkPoints, vtkStringArray
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkCommonMath import vtkMatrix4x4

import mtfluoronav as mt
from mtfn_test_support import TempDirTestCase, run_cli, run_tests


def torso_ct(path):
    """A water ellipse cylinder with a bone rod: a patient stand-in, 4 mm voxels."""
    k, j, i = np.meshgrid(np.arange(40), np.arange(50), np.arange(70), indexing="ij")
    hu = np.full(i.shape, -1000.0, dtype=np.float32)
    hu[((i - 34.5) / 32.0) ** 2 + ((j - 24.5) / 22.0) ** 2 <= 1] = 20
    hu[((i - 34.5) ** 2 + (j - 30.5) ** 2) <= 9] = 900
    mt.vtkMTFNImageIO().WriteVolume(mt.numpy_to_image(hu, (4, 4, 4), (-138, -98, -78)), path, True)


class PoseEstimatorTest(TempDirTestCase):
    @classmethod
    def setUpClass(cls):
        import tempfile
        cls._case_tmp = tempfile.TemporaryDirectory(prefix="mtfn-py-pose-")
        tmp = cls._case_tmp.name
        ct = os.path.join(tmp, "ct.mha")
        torso_ct(ct)
        cls.case = os.path.join(tmp, "case")
        run_cli("simulate", "--ct", ct, "-o", cls.case, "--primary", "12", "--secondary", "-8", "--width", "512",
                "--height", "512", "--pixel-spacing", "0.58", "--n-targets", "5", "--seed", "3", "--threads", "2")
        cls.cli_result = os.path.join(tmp, "result.json")
        run_cli("pose", cls.case, "-o", cls.cli_result)

    @classmethod
    def tearDownClass(cls):
        cls._case_tmp.cleanup()

    def read_case(self):
        reader = mt.vtkMTFNCaseReader()
        reader.ReadCase(self.case)
        image, camera, frame = vtkImageData(), mt.vtkMTFNCArmCamera(), mt.vtkMTFNFrameDefinition()
        reader.GetFluoro(image)
        reader.GetCamera(camera)
        reader.GetFrame(frame)
        return reader, image, camera, frame

    def estimate(self, prior=None):
        reader, image, camera, frame = self.read_case()
        e = mt.vtkMTFNCArmPoseEstimator()
        e.SetInputImage(image)
        e.SetCamera(camera)
        e.SetFrame(frame)
        e.SetNumberOfThreads(2)
        if prior is not None:
            e.SetPriorFGToSource(prior)
        e.Estimate()
        return e, reader, camera, frame

    def test_equals_command_line_and_truth(self):
        e, reader, camera, frame = self.estimate()
        with open(self.cli_result) as f:
            cli = json.load(f)
        got = mt.matrix_to_numpy(e.GetFGToSource())
        np.testing.assert_allclose(got, np.array(cli["FGToSource"]), atol=1e-9)
        np.testing.assert_allclose(mt.matrix_to_numpy(e.GetProjectionMatrix())[:3], np.array(cli["P"]), rtol=1e-9,
                                   atol=1e-9)
        ids = vtkIntArray()
        e.GetMatchedFiducialIds(ids)
        self.assertEqual([ids.GetValue(i) for i in range(ids.GetNumberOfTuples())], cli["fiducials_used"])
        self.assertAlmostEqual(e.GetReprojectionRMSPx(), cli["reprojection_rms_px"], places=9)

        # Against the truth, with the engine test's own tolerances.
        truth = vtkMatrix4x4()
        self.assertTrue(reader.GetTruthFGToSource(truth))
        metrics = mt.vtkMTFNMetrics()
        self.assertLess(metrics.RotationErrorDeg(truth, e.GetFGToSource()), 1.5)
        self.assertGreaterEqual(e.GetNumberOfMatchedFiducials(), 12)
        self.assertLess(e.GetPnPRMSPx(), 2.0)
        centres = vtkPoints()
        frame.GetFiducialCenters(centres)
        P = mt.matrix_to_numpy(e.GetProjectionMatrix())[:3]
        worst = 0.0
        for p in mt.points_to_numpy(centres):
            uv_truth = [0.0, 0.0]
            camera.ProjectPoint(truth, p, uv_truth)
            q = P @ np.append(p, 1.0)
            worst = max(worst, np.hypot(q[0] / q[2] - uv_truth[0], q[1] / q[2] - uv_truth[1]))
        self.assertLess(worst, 2.0)
        flags = vtkStringArray()
        e.GetFlags(flags)
        self.assertEqual(flags.GetNumberOfValues(), 0)
        self.assertFalse(e.HasFlag("low_fiducial_count"))

    def test_prior_gives_the_pose_too(self):
        # With a prior the detection searches near the predicted fiducials only: the pose is
        # as close to the truth as without (the engine test's tolerance), not bit-identical.
        free, reader, camera, _ = self.estimate()
        truth = vtkMatrix4x4()
        reader.GetTruthFGToSource(truth)
        with_prior, _, _, _ = self.estimate(prior=truth)
        metrics = mt.vtkMTFNMetrics()
        for e in (free, with_prior):
            self.assertLess(metrics.RotationErrorDeg(truth, e.GetFGToSource()), 1.5)
            uv, uv_truth = [0.0, 0.0], [0.0, 0.0]
            camera.ProjectPoint(e.GetFGToSource(), [0.0, 0.0, 0.0], uv)
            camera.ProjectPoint(truth, [0.0, 0.0, 0.0], uv_truth)
            self.assertLess(np.hypot(uv[0] - uv_truth[0], uv[1] - uv_truth[1]), 1.5)

    def test_image_without_frame_is_a_processing_error(self):
        _, image, camera, frame = self.read_case()
        blank = mt.numpy_to_image(np.zeros_like(mt.image_to_numpy(image)))
        e = mt.vtkMTFNCArmPoseEstimator()
        e.SetInputImage(blank)
        e.SetCamera(camera)
        e.SetFrame(frame)
        with self.assertRaises(mt.ProcessingError) as err:
            e.Estimate()
        self.assertIn("fiducial", str(err.exception))

    def test_display_image_conversion_equals_the_case_reader(self):
        # The case's fluoro.png holds photon counts (attenuating dark); the reader converts by
        # carm.json; vtkMTFNFluoroImage must give the same from the raw image and I0.
        _, expected, _, _ = self.read_case()
        with open(os.path.join(self.case, "carm.json")) as f:
            carm = json.load(f)
        self.assertEqual(carm["intensity"], "display")
        raw = vtkImageData()
        mt.vtkMTFNImageIO().ReadImage(os.path.join(self.case, "fluoro.png"), raw)
        conv = mt.vtkMTFNFluoroImage()
        i0 = carm["display"]["i0"]
        conv.SetI0(0 if i0 == "max" else i0)
        out = vtkImageData()
        conv.ToLineIntegral(raw, out)
        np.testing.assert_array_equal(mt.image_to_numpy(out), mt.image_to_numpy(expected))
        # A flip mirrors it.
        conv.SetFlip(mt.vtkMTFNFluoroImage.FlipU)
        conv.ToLineIntegral(raw, out)
        np.testing.assert_array_equal(mt.image_to_numpy(out), mt.image_to_numpy(expected)[:, ::-1])

    def test_wrong_image_size_is_an_input_error(self):
        _, image, camera, frame = self.read_case()
        e = mt.vtkMTFNCArmPoseEstimator()
        e.SetInputImage(mt.numpy_to_image(np.zeros((100, 120), dtype=np.float32)))
        e.SetCamera(camera)
        e.SetFrame(frame)
        with self.assertRaises(mt.InputError):
            e.Estimate()


if __name__ == "__main__":
    run_tests()
