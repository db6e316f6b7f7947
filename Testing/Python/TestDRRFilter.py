"""vtkMTFNDRRFilter: the DRR from Python equals the command line's `mtfn drr` on the same CT,
camera and pose; the closed form of a uniform box; the oriented-image geometry."""
import os

import numpy as np

import mtfluoronav as mt
from vtkmodules.vtkCommonDataModel import vtkImageData
from mtfn_test_support import TempDirTestCase, ap_pose, rotation, run_cli, run_tests, write_json

# An oriented phantom: anisotropic voxels, a direction matrix that is not the identity and an
# off-centre origin, so any mistake in the geometry moves the DRR.
SIZE = (40, 48, 36)            # i, j, k
SPACING = (1.5, 1.25, 2.0)
ORIGIN = (-30.0, -20.0, -35.0)
DIRECTION = rotation((1, 2, 3), 0.3)


def phantom_hu():
    k, j, i = np.meshgrid(np.arange(SIZE[2]), np.arange(SIZE[1]), np.arange(SIZE[0]), indexing="ij")
    hu = np.full(i.shape, -1000.0, dtype=np.float32)
    ell = ((i - 20) / 14.0) ** 2 + ((j - 24) / 18.0) ** 2 + ((k - 18) / 12.0) ** 2 <= 1
    hu[ell] = 300
    hu[(abs(i - 14) <= 3) & (abs(j - 30) <= 4) & (abs(k - 15) <= 8)] = 1200
    return hu


def centre():
    return np.asarray(ORIGIN) + DIRECTION @ (np.asarray(SPACING) * (np.asarray(SIZE) - 1) / 2.0)


def camera(width=200, height=180):
    c = mt.vtkMTFNCArmCamera()
    c.SetImageSize(width, height)
    c.SetPixelSpacing(0.6, 0.6)
    c.SetSID(1000)
    c.SetPrincipalPoint(101.3, 88.7)
    return c


def oblique_pose():
    """A few degrees off AP about the phantom's centre, and shifted, so no ray runs along a
    voxel axis and the phantom stays in view."""
    T = ap_pose(centre(), 600)
    R = rotation((0.2, 1, 0.1), np.radians(7))
    c = np.array([0.0, 0.0, 600.0])  # the phantom's centre in Source
    T[:3, :3] = R @ T[:3, :3]
    T[:3, 3] = R @ (T[:3, 3] - c) + c + np.array([4.0, -3.0, 10.0])
    return T


def drr(ct, cam, pose, **options):
    f = mt.vtkMTFNDRRFilter()
    f.SetInputData(ct)
    f.SetCamera(cam)
    f.SetPatientToSource(mt.numpy_to_matrix(pose))
    for name, value in options.items():
        getattr(f, "Set" + name)(value)
    f.Update()
    return mt.image_to_numpy(f.GetOutput()).copy(), f


class DRRFilterTest(TempDirTestCase):
    def write_inputs(self, ct, cam, pose):
        ct_path = os.path.join(self.tmp, "ct.mha")
        mt.vtkMTFNImageIO().WriteVolume(ct, ct_path, False)
        carm = os.path.join(self.tmp, "carm.json")
        w, h = cam.GetImageSize()
        write_json(carm, {"image_size": [w, h], "pixel_spacing": list(cam.GetPixelSpacing()), "sid": cam.GetSID(),
                          "principal_point": list(cam.GetPrincipalPoint()), "intensity": "line_integral"})
        pose_path = os.path.join(self.tmp, "pose.json")
        write_json(pose_path, {"PatientToSource": pose.tolist()})
        return ct_path, carm, pose_path

    def cli_drr(self, ct_path, carm, pose_path, *extra):
        out = os.path.join(self.tmp, "drr.mha")
        run_cli("drr", "--ct", ct_path, "--carm", carm, "--pose", pose_path, "-o", out, *extra)
        image = vtkImageData()
        mt.vtkMTFNImageIO().ReadImage(out, image)
        return mt.image_to_numpy(image).copy()

    def test_equals_command_line(self):
        ct = mt.numpy_to_image(phantom_hu(), SPACING, ORIGIN, DIRECTION)
        cam, pose = camera(), oblique_pose()
        inputs = self.write_inputs(ct, cam, pose)
        for extra, options in [((), {}), (("--level", "2"), {"Level": 2}),
                               (("--sampling", "voxel-planes", "--mu-water", "0.02"), {"Sampling": 1, "MuWater": 0.02}),
                               (("--exact",), {"Exact": True})]:
            with self.subTest(options=options):
                expected = self.cli_drr(*inputs, *extra)
                got, _ = drr(ct, cam, pose, **options)
                self.assertEqual(got.shape, expected.shape)
                self.assertGreater(expected.max(), 1.0)  # the phantom is in view
                # The same engine code on the same float voxels: equal up to float rounding.
                np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5)

    def test_ijk_to_lps_matrix_replaces_the_image_geometry(self):
        hu = phantom_hu()
        cam, pose = camera(), oblique_pose()
        expected, _ = drr(mt.numpy_to_image(hu, SPACING, ORIGIN, DIRECTION), cam, pose)
        # Slicer's way: an image with unit geometry, the geometry beside it.
        ijk_to_lps = np.eye(4)
        ijk_to_lps[:3, :3] = DIRECTION @ np.diag(SPACING)
        ijk_to_lps[:3, 3] = ORIGIN
        got, _ = drr(mt.numpy_to_image(hu), cam, pose, IJKToLPSMatrix=mt.numpy_to_matrix(ijk_to_lps))
        np.testing.assert_allclose(got, expected, rtol=1e-5, atol=1e-5)
        # ...and without it the unit geometry really gives another picture.
        other, _ = drr(mt.numpy_to_image(hu), cam, pose)
        self.assertGreater(np.abs(other - expected).max(), 1.0)

    def test_uniform_box_closed_form(self):
        # A water box (0 HU) of 30 x 40 x 50 voxels of 1 x 1 x 2 mm, seen along its k axis through
        # its centre: the exact tracer's central line integral is mu_water * 100 mm.
        hu = np.zeros((50, 40, 30), dtype=np.float32)
        sp = (1.0, 1.0, 2.0)
        ct = mt.numpy_to_image(hu, sp, (0, 0, 0))
        c = np.array([14.3, 19.2, 49.0])  # off the voxel boundaries, along k through the box
        pose = np.eye(4)
        pose[:3, 3] = np.array([0, 0, 700.0]) - c
        cam = mt.vtkMTFNCArmCamera()
        cam.SetImageSize(33, 33)  # principal point (16, 16): the central pixel
        cam.SetPixelSpacing(0.5, 0.5)
        cam.SetSID(1000)
        mu = 0.0194
        got, _ = drr(ct, cam, pose, Exact=True)
        self.assertAlmostEqual(float(got[16, 16]), mu * 100.0, delta=1e-4)
        # Ray marching agrees to its sampling error.
        marched, _ = drr(ct, cam, pose)
        self.assertAlmostEqual(float(marched[16, 16]), mu * 100.0, delta=0.02 * mu * 100)

    def test_output_geometry_and_pose_update(self):
        ct = mt.numpy_to_image(phantom_hu(), SPACING, ORIGIN, DIRECTION)
        cam = camera(201, 181)
        image, f = drr(ct, cam, oblique_pose(), Level=4)
        out = f.GetOutput()
        self.assertEqual(out.GetDimensions(), (50, 45, 1))   # floor(201/4) x floor(181/4)
        self.assertEqual(out.GetSpacing(), (2.4, 2.4, 1.0))
        # A new pose re-casts (the attenuation volume is kept) and gives the DRR of that pose.
        moved = oblique_pose()
        moved[:3, 3] += np.array([12.0, 0.0, 0.0])
        f.SetPatientToSource(mt.numpy_to_matrix(moved))
        f.Update()
        fresh, _ = drr(ct, cam, moved, Level=4)
        np.testing.assert_array_equal(mt.image_to_numpy(f.GetOutput()), fresh)
        self.assertGreater(np.abs(fresh - image).max(), 0.5)
        # mu scales the DRR linearly (mu = mu_water max(0, 1 + HU/1000)).
        f.SetMuWater(2 * 0.0194)
        f.Update()
        np.testing.assert_allclose(mt.image_to_numpy(f.GetOutput()), 2 * fresh, rtol=1e-5, atol=1e-6)


if __name__ == "__main__":
    run_tests()
