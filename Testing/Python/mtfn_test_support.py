"""Shared pieces of the Python tests: the command-line tool, temporary folders, phantoms."""
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np

import mtfluoronav as mt

CLI = os.environ.get("MTFN_CLI", "mtfn")
SHARED_DATA = os.environ.get("MTFN_SHARED_DATA", "")
SOURCE_DIR = os.environ.get("MTFN_SOURCE_DIR", "")
SKIPPED = 77  # ctest's SKIP_RETURN_CODE


def run_cli(*args):
    """Run `mtfn ARGS`; raise with its output when it fails."""
    p = subprocess.run([CLI] + [str(a) for a in args], capture_output=True, text=True)
    if p.returncode != 0:
        raise AssertionError("mtfn %s failed (%d):\n%s%s" % (" ".join(map(str, args)), p.returncode, p.stdout, p.stderr))
    return p.stdout


def write_json(path, value):
    with open(path, "w") as f:
        json.dump(value, f)


def ap_pose(centre_lps, sod):
    """T_Patient^Source of the AP view (Docs/Conventions.md): +x_Source to the patient's
    right (-x LPS), +y_Source to the feet (-z), +z_Source anterior (-y), the CT centre on the
    principal ray at `sod` mm from the focal spot."""
    R = np.array([[-1.0, 0, 0], [0, 0, -1.0], [0, -1.0, 0]])
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.array([0.0, 0.0, sod]) - R @ np.asarray(centre_lps, dtype=float)
    return T


def rotation(axis, angle):
    axis = np.asarray(axis, dtype=float)
    axis = axis / np.linalg.norm(axis)
    K = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def run_tests():
    """unittest.main that exits 77 when every test was skipped (ctest then reports a skip)."""
    result = unittest.main(exit=False, verbosity=2).result
    if not result.wasSuccessful():
        raise SystemExit(1)
    if result.testsRun and len(result.skipped) == result.testsRun:
        raise SystemExit(SKIPPED)


class TempDirTestCase(unittest.TestCase):
    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory(prefix="mtfn-py-")
        self.tmp = self._tmp.name

    def tearDown(self):
        self._tmp.cleanup()
