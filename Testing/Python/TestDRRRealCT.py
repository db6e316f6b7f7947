"""The DRR of the real CT (../shared/data/ct/totalseg_example_ct_sm.nii.gz) from Python equals
the command line's on the same file, camera and pose. Skipped (exit 77) when the CT is absent."""
import os
import unittest

import numpy as np
from vtkmodules.vtkCommonDataModel import vtkImageData

import mtfluoronav as mt
from mtfn_test_support import SHARED_DATA, TempDirTestCase, ap_pose, run_cli, run_tests, write_json

CT = os.path.join(SHARED_DATA, "ct", "totalseg_example_ct_sm.nii.gz")


@unittest.skipUnless(os.path.isfile(CT), "the real CT is absent: " + CT)
class RealCTTest(TempDirTestCase):
    def test_equals_command_line(self):
        io = mt.vtkMTFNImageIO()
        ct = vtkImageData()
        io.ReadVolume(CT, ct)
        # The CT's geometry as ITK reads it (the direction matrix included).
        ijk_centre = (np.asarray(ct.GetDimensions()) - 1) / 2.0
        d = mt.matrix_to_numpy(ct.GetDirectionMatrix())
        centre = np.asarray(ct.GetOrigin()) + d @ (np.asarray(ct.GetSpacing()) * ijk_centre)
        pose = ap_pose(centre, 700)
        carm = os.path.join(self.tmp, "carm.json")
        write_json(carm, {"image_size": [512, 512], "pixel_spacing": [0.6, 0.6], "sid": 1100,
                          "intensity": "line_integral"})
        pose_path = os.path.join(self.tmp, "pose.json")
        write_json(pose_path, {"PatientToSource": pose.tolist()})
        out = os.path.join(self.tmp, "drr.mha")
        run_cli("drr", "--ct", CT, "--carm", carm, "--pose", pose_path, "--level", "4", "-o", out)
        expected = vtkImageData()
        io.ReadImage(out, expected)
        expected = mt.image_to_numpy(expected)

        camera = mt.vtkMTFNCArmCamera()
        camera.ReadJSON(carm)
        f = mt.vtkMTFNDRRFilter()
        f.SetInputData(ct)
        f.SetCamera(camera)
        f.SetPatientToSource(mt.numpy_to_matrix(pose))
        f.SetLevel(4)
        f.Update()
        got = mt.image_to_numpy(f.GetOutput())
        self.assertEqual(got.shape, (128, 128))
        self.assertGreater(expected.max(), 2.0)  # the body is in view
        np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5)


if __name__ == "__main__":
    run_tests()
