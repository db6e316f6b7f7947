"""Engine errors reach Python as exceptions carrying the engine's message (InputError,
ProcessingError), and as ErrorEvents on the unchecked classes; never as a crash."""
import os
import numpy as np
from vtkmodules.util.misc import calldata_type
from vtkmodules.vtkCommonCore import VTK_STRING, vtkCommand, vtkObject
from vtkmodules.vtkCommonDataModel import vtkImageData

import mtfluoronav as mt
from mtfluoronav import vtkMTFN as unchecked
from mtfn_test_support import TempDirTestCase, run_tests


def small_ct():
    return mt.numpy_to_image(np.zeros((8, 8, 8), dtype=np.float32), (1, 1, 1), (-4, -4, -4))


def camera():
    c = mt.vtkMTFNCArmCamera()
    c.SetImageSize(16, 16)
    c.SetPixelSpacing(1, 1)
    c.SetSID(1000)
    return c


class ErrorTest(TempDirTestCase):
    @classmethod
    def setUpClass(cls):
        # The messages are checked through the exceptions; VTK's output window would only repeat them.
        vtkObject.GlobalWarningDisplayOff()

    @classmethod
    def tearDownClass(cls):
        vtkObject.GlobalWarningDisplayOn()

    def test_missing_file_names_the_path(self):
        path = os.path.join(self.tmp, "absent.nrrd")
        with self.assertRaises(mt.InputError) as e:
            mt.vtkMTFNImageIO().ReadVolume(path, vtkImageData())
        self.assertIn("absent.nrrd", str(e.exception))
        self.assertIsInstance(e.exception, ValueError)

    def test_malformed_carm_json_names_the_field(self):
        path = os.path.join(self.tmp, "carm.json")
        with open(path, "w") as f:
            f.write('{"image_size": [100, 100], "pixel_spacing": [0.5, 0.5], "sid": -3, "intensity": "line_integral"}')
        with self.assertRaises(mt.InputError) as e:
            camera().ReadJSON(path)
        self.assertIn("sid", str(e.exception))

    def test_non_rigid_pose_in_the_pipeline(self):
        f = mt.vtkMTFNDRRFilter()
        f.SetInputData(small_ct())
        f.SetCamera(camera())
        pose = np.eye(4)
        pose[0, 0] = 2.0  # a scaling: not rigid
        pose[2, 3] = 500
        f.SetPatientToSource(mt.numpy_to_matrix(pose))
        for _ in range(2):  # a failed update fails again, it does not return a stale image
            with self.assertRaises(mt.InputError) as e:
                f.Update()
            self.assertIn("not rigid", str(e.exception))
        self.assertEqual(f.GetOutput().GetNumberOfPoints(), 0)
        # Fixed, the same filter works.
        pose[0, 0] = 1.0
        f.SetPatientToSource(mt.numpy_to_matrix(pose))
        f.Update()
        self.assertEqual(f.GetOutput().GetDimensions(), (16, 16, 1))
        self.assertEqual(f.GetLastErrorKind(), 0)

    def test_missing_camera_and_bad_level(self):
        f = mt.vtkMTFNDRRFilter()
        f.SetInputData(small_ct())
        f.SetPatientToSource(mt.numpy_to_matrix(np.eye(4)))
        with self.assertRaises(mt.InputError) as e:
            f.Update()
        self.assertIn("Camera", str(e.exception))
        f.SetCamera(camera())
        f.SetLevel(0)
        with self.assertRaises(mt.InputError) as e:
            f.Update()
        self.assertIn("Level", str(e.exception))

    def test_focal_spot_inside_the_volume(self):
        f = mt.vtkMTFNDRRFilter()
        f.SetInputData(small_ct())
        f.SetCamera(camera())
        f.SetPatientToSource(mt.numpy_to_matrix(np.eye(4)))  # the focal spot at the CT's centre
        with self.assertRaises(mt.InputError):
            f.Update()

    def test_error_event_carries_the_message(self):
        # The unchecked class (what Slicer's console sees) reports by ErrorEvent.
        messages = []

        @calldata_type(VTK_STRING)  # call data (the message) reaches observers that declare its type
        def observer(caller, event, data):
            messages.append(data)

        io = unchecked.vtkMTFNImageIO()
        io.AddObserver(vtkCommand.ErrorEvent, observer)
        vtkObject.GlobalWarningDisplayOn()  # vtkErrorMacro reports only while this is on
        try:
            ok = io.ReadImage(os.path.join(self.tmp, "none.png"), vtkImageData())
        finally:
            vtkObject.GlobalWarningDisplayOff()
        self.assertFalse(ok)
        self.assertEqual(io.GetLastErrorKind(), 2)
        self.assertIn("none.png", io.GetLastErrorMessage())
        self.assertEqual(len(messages), 1)
        self.assertIn("none.png", messages[0])


if __name__ == "__main__":
    run_tests()
