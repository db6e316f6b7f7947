"""Docs/Python.md's walk-through runs as written: its python blocks are executed in order, in
one namespace, with CT_PATH (the example CT where present, else a phantom torso) and FRAME_PATH
set; then the figures its comments promise are checked."""
import os
import re

import numpy as np

import mtfluoronav as mt
from mtfn_test_support import SHARED_DATA, SOURCE_DIR, TempDirTestCase, run_tests

GUIDE = os.path.join(SOURCE_DIR, "Docs", "Python.md")
REAL_CT = os.path.join(SHARED_DATA, "ct", "totalseg_example_ct_sm.nii.gz")


def phantom_ct(path):
    """A water torso with bone blocks, for machines without the example CT."""
    k, j, i = np.meshgrid(np.arange(40), np.arange(36), np.arange(50), indexing="ij")
    hu = np.full(i.shape, -1000.0, dtype=np.float32)
    hu[((i - 24.5) / 22.0) ** 2 + ((j - 17.5) / 15.0) ** 2 <= 1] = 30
    for n, kc in enumerate(range(4, 38, 7)):
        hu[(abs(i - 25 - n) <= 3 + n % 2) & (abs(j - 23) <= 3) & (abs(k - kc) <= 2)] = 800 + 80 * n
    hu[(i - 14) ** 2 + (j - 14) ** 2 + (k - 20) ** 2 <= 9] = 1200
    mt.vtkMTFNImageIO().WriteVolume(mt.numpy_to_image(hu, (4, 4, 4), (-98, -70, -78)), path, True)


class PythonGuideTest(TempDirTestCase):
    def test_walk_through(self):
        with open(GUIDE) as f:
            blocks = re.findall(r"```python\n(.*?)```", f.read(), re.S)
        self.assertGreaterEqual(len(blocks), 6)
        if os.path.isfile(REAL_CT):
            ct_path = REAL_CT
        else:
            ct_path = os.path.join(self.tmp, "phantom.mha")
            phantom_ct(ct_path)
        namespace = {"CT_PATH": ct_path,
                     "FRAME_PATH": os.path.join(SOURCE_DIR, "Resources", "Frames", "MountingFrame19.frame.json")}
        cwd = os.getcwd()
        os.chdir(self.tmp)
        try:
            for n, block in enumerate(blocks):
                exec(compile(block, "%s, python block %d" % (GUIDE, n + 1), "exec"), namespace)
        finally:
            os.chdir(cwd)
        ns = namespace
        self.assertGreaterEqual(ns["pose"].GetNumberOfMatchedFiducials(), 10)
        self.assertLess(ns["pose_error_deg"], 1.0)
        self.assertGreater(ns["mpd_start"], 2.0)
        self.assertLess(ns["mpd"], 1.0)
        self.assertLess(ns["registration"].GetCost(), ns["registration"].GetInitialCost())
        self.assertIn("no-such-ct.nrrd", ns["message"])
        self.assertEqual(ns["overlay"].shape, (254, 254))
        self.assertGreater(float(ns["overlay"].max()), 1.0)


if __name__ == "__main__":
    run_tests()
