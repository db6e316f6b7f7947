"""`cmake --install` gives a usable package: mtfluoronav imports from the install prefix alone
(no build tree on the path, no LD_LIBRARY_PATH: the installed RUNPATHs find the libraries) and
renders a DRR with the closed-form value of a water box."""
import os
import subprocess
import sys

from mtfn_test_support import TempDirTestCase, run_tests

CHECK = r'''
import sys
import numpy as np
import mtfluoronav as mt
assert mt.__file__.startswith(sys.argv[1]), mt.__file__
ct = mt.numpy_to_image(np.zeros((20, 20, 20), dtype=np.float32), (1, 1, 1), (0, 0, 0))
pose = np.eye(4)
pose[:3, 3] = [-9.3, -9.6, 600.0]
cam = mt.vtkMTFNCArmCamera()
cam.SetImageSize(9, 9)
cam.SetPixelSpacing(0.5, 0.5)
cam.SetSID(1000)
f = mt.vtkMTFNDRRFilter()
f.SetInputData(ct)
f.SetCamera(cam)
f.SetPatientToSource(mt.numpy_to_matrix(pose))
f.ExactOn()
f.Update()
value = float(mt.image_to_numpy(f.GetOutput())[4, 4])
assert abs(value - 0.0194 * 20) < 1e-5, value
try:
    mt.vtkMTFNImageIO().ReadVolume("/nonexistent/ct.nrrd", mt.numpy_to_image(np.zeros((1, 1))))
except mt.InputError as e:
    assert "ct.nrrd" in str(e)
else:
    raise AssertionError("no InputError")
print("installed package ok")
'''


class InstallTest(TempDirTestCase):
    def test_installed_package(self):
        prefix = os.path.join(self.tmp, "prefix")
        p = subprocess.run([os.environ["MTFN_CMAKE"], "--install", os.environ["MTFN_BUILD_DIR"], "--prefix", prefix],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        package_dir = os.path.join(prefix, os.environ["MTFN_PYTHON_DESTINATION"])
        self.assertTrue(os.path.isfile(os.path.join(package_dir, "mtfluoronav", "__init__.py")))
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH")}
        env["PYTHONPATH"] = package_dir
        p = subprocess.run([sys.executable, "-c", CHECK, package_dir], capture_output=True, text=True, env=env,
                           cwd=self.tmp)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertIn("installed package ok", p.stdout)


if __name__ == "__main__":
    run_tests()
