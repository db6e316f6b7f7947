"""MTFluoroNav scripted module: the workflow panel of magnetic-tracking-assisted,
fluoroscopy-guided navigation. The panel is thin: computations run in the engine
(slicer.vtkMTFN..., from the hidden module MTFluoroNavEngine) and in the Slicer-free
MTFluoroNavLib package, which is tested without Slicer (Testing/Python/TestModuleLogic.py).
Research software, not a medical device."""
import os
import time

import numpy as np
import qt
import slicer
import vtk
from slicer.ScriptedLoadableModule import (ScriptedLoadableModule, ScriptedLoadableModuleLogic,
                                           ScriptedLoadableModuleTest, ScriptedLoadableModuleWidget)
from slicer.util import VTKObservationMixin

from MTFluoroNavLib import calibration, devices, flags, frames, navigation, workflow

CONNECTOR_NAME = "PlusServerConnector"
REFERENCE_NAME = "ReferenceToTracker"
REFRESH_MS = 100  # the panel reads the navigation state ten times a second


def array_from_matrix(m):
    return np.array([[m.GetElement(r, c) for c in range(4)] for r in range(4)])


def matrix_from_array(a):
    m = vtk.vtkMatrix4x4()
    m.DeepCopy(np.asarray(a, dtype=float).ravel().tolist())
    return m


def engine_check(obj, ok=True):
    """The engine's classes report errors on the object (no C++ exception reaches Python)."""
    if not ok or obj.GetLastErrorKind():
        raise RuntimeError(obj.GetLastErrorMessage())


class MTFluoroNav(ScriptedLoadableModule):
    def __init__(self, parent):
        ScriptedLoadableModule.__init__(self, parent)
        self.parent.title = "MTFluoroNav"
        self.parent.categories = ["IGT"]
        self.parent.dependencies = ["MTFluoroNavEngine", "OpenIGTLinkIF"]
        self.parent.contributors = ["MTFluoroNav team"]
        self.parent.helpText = ("Navigation with a magnetic tracker and a C-arm: C-arm pose from the mounting "
                                "frame's fiducials, fluoro-CT registration, 2D and 3D needle guidance. "
                                "Research software, not a medical device.")
        self.parent.acknowledgementText = "Method after Xing et al. (Robarts Research Institute / NDI)."


class MTFluoroNavWidget(ScriptedLoadableModuleWidget, VTKObservationMixin):
    def __init__(self, parent=None):
        ScriptedLoadableModuleWidget.__init__(self, parent)
        VTKObservationMixin.__init__(self)
        self.logic = None
        self.state = workflow.WorkflowState()
        self.session = None
        self.timer = None

    def setup(self):
        ScriptedLoadableModuleWidget.setup(self)
        ui_widget = slicer.util.loadUI(self.resourcePath("UI/MTFluoroNav.ui"))
        self.layout.addWidget(ui_widget)
        self.ui = slicer.util.childWidgetVariables(ui_widget)
        ui_widget.setMRMLScene(slicer.mrmlScene)
        self.logic = MTFluoroNavLogic()
        self.ui.framePathLineEdit.currentPath = self.logic.default_frame_path()
        self.ui.connectButton.clicked.connect(self.on_connect)
        self.ui.ctNodeComboBox.currentNodeChanged.connect(self.on_ct)
        self.ui.collectPointButton.clicked.connect(self.on_collect)
        self.ui.undoPointButton.clicked.connect(self.on_undo)
        self.ui.calibrateButton.clicked.connect(self.on_calibrate)
        self.ui.estimatePoseButton.clicked.connect(self.on_pose)
        self.ui.registerButton.clicked.connect(self.on_register)
        self.ui.cancelButton.clicked.connect(self.logic.cancel_registration)
        self.ui.navigateButton.clicked.connect(self.on_navigate)
        self.update_status()

    def cleanup(self):
        if self.timer is not None:
            self.timer.stop()
        if self.logic is not None:
            self.logic.stop_navigation()
        self.removeObservers()

    def update_status(self):
        self.ui.flagsLabel.text = "\n".join(self.state.status_lines())

    def show_error(self, where, error):
        slicer.util.errorDisplay("%s: %s" % (where, error))

    def on_connect(self):
        try:
            connected = self.logic.connect(self.ui.hostLineEdit.text, self.ui.portSpinBox.value)
        except RuntimeError as e:
            return self.show_error("Connection", e)
        self.state.connected = connected
        self.ui.connectionStatusLabel.text = "Connected." if connected else "Connecting..."
        self.update_status()

    def on_ct(self, node):
        self.state.ct_loaded = node is not None
        self.update_status()

    def on_collect(self):
        stylus = self.ui.stylusNodeComboBox.currentNode()
        if stylus is None:
            return self.show_error("Calibration", "choose the stylus transform (StylusToTracker)")
        if self.session is None:
            self.session = self.logic.new_calibration_session()
        self.session.collect(array_from_matrix(self.logic.matrix_to_parent(stylus)))
        self.ui.calibrationProgressLabel.text = self.session.progress_text()
        self.ui.calibrateButton.enabled = self.session.next_sphere() is None

    def on_undo(self):
        if self.session and self.session.points:
            self.session.undo(max(self.session.points))
            self.ui.calibrationProgressLabel.text = self.session.progress_text()
            self.ui.calibrateButton.enabled = False

    def on_calibrate(self):
        try:
            fre, fl = self.logic.calibrate_tracker(self.session)
        except calibration.CalibrationError as e:
            return self.show_error("Calibration", e)
        self.state.tracker_to_fg_fre_mm = fre
        self.ui.freLabel.text = "FRE %.2f mm. %s" % (fre, " ".join(flags.lines(fl)))
        self.update_status()

    def on_pose(self):
        try:
            pose = self.logic.estimate_pose(self.ui.fluoroNodeComboBox.currentNode(), self.ui.framePathLineEdit.currentPath)
        except RuntimeError as e:
            self.state.pose_flags = None
            return self.show_error("C-arm pose", e)
        names = self.logic.flags_of(pose)
        self.state.pose_flags = names
        self.ui.poseQualityLabel.text = "%d fiducials, reprojection %.2f px. %s" % (
            pose.GetNumberOfMatchedFiducials(), pose.GetReprojectionRMSPx(), " ".join(flags.lines(names)))
        self.update_status()

    def on_register(self):
        self.ui.registerButton.enabled = False
        self.ui.cancelButton.enabled = True
        try:
            reg = self.logic.register(self.ui.ctNodeComboBox.currentNode(), self.ui.fluoroNodeComboBox.currentNode(),
                                      progress=self.on_progress)
            self.state.registration_status = "ok"
            self.ui.registrationStatusLabel.text = "Cost %.3f after %d evaluations." % (reg.GetCost(), reg.GetEvaluations())
        except RuntimeError as e:
            self.state.registration_status = "failed"
            self.show_error("Registration", e)
        finally:
            self.ui.registerButton.enabled = True
            self.ui.cancelButton.enabled = False
        self.update_status()

    def on_progress(self, fraction):
        self.ui.registrationProgressBar.value = int(100 * fraction)
        slicer.app.processEvents()

    def on_navigate(self):
        if self.logic.navigating():
            self.timer.stop()
            self.logic.stop_navigation()
            self.ui.navigateButton.text = "Start navigation"
            self.ui.navigationStatusLabel.text = "Navigation stopped."
            return
        needle = self.ui.needleNodeComboBox.currentNode()
        if needle is None:
            return self.show_error("Navigation", "choose the needle transform (NeedleToTracker)")
        try:
            self.logic.start_navigation(needle, self.ui.fluoroNodeComboBox.currentNode(),
                                        self.ui.ctNodeComboBox.currentNode(),
                                        follow_tip=self.ui.navigation3DRadioButton.checked)
        except (RuntimeError, navigation.NavigationError) as e:
            return self.show_error("Navigation", e)
        self.ui.navigateButton.text = "Stop navigation"
        if self.timer is None:
            self.timer = qt.QTimer()
            self.timer.setInterval(REFRESH_MS)
            self.timer.timeout.connect(self.on_navigation_tick)
        self.timer.start()

    def on_navigation_tick(self):
        """Read the session's state (never waits on the engine) and show it."""
        try:
            view = self.logic.refresh_navigation()
        except navigation.NavigationError as e:
            self.ui.navigationStatusLabel.text = str(e)
            return
        self.ui.navigationStatusLabel.text = view.status_text()
        self.ui.flagsLabel.text = "\n".join(self.state.status_lines() + view.flag_lines())


class MTFluoroNavLogic(ScriptedLoadableModuleLogic):
    """Owns the engine objects of one session and the MRML nodes they feed."""

    def __init__(self):
        ScriptedLoadableModuleLogic.__init__(self)
        self.camera = slicer.vtkMTFNCArmCamera()
        self.frame = None
        self.pose = None
        self.registration = None
        self.tracker_to_fg = None
        self.patient_to_source = None
        self.nav = None  # the live navigation: session, feeder, observed nodes, views to drive
        # The monitor's OCR reads Tesseract's model from the extension's resources (the
        # superbuild installs it there) unless TESSDATA_PREFIX says otherwise.
        tessdata = os.path.join(os.path.dirname(os.path.abspath(__file__)), "Resources", "tessdata")
        if "TESSDATA_PREFIX" not in os.environ and os.path.isdir(tessdata):
            os.environ["TESSDATA_PREFIX"] = tessdata

    # ---- nodes
    def default_frame_path(self):
        here = os.path.dirname(os.path.abspath(__file__))
        for candidate in (os.path.join(here, "Resources", "Frames", "MountingFrame19.frame.json"),
                          os.path.join(here, "..", "Resources", "Frames", "MountingFrame19.frame.json")):
            if os.path.isfile(candidate):
                return os.path.normpath(candidate)
        return ""

    def node(self, class_name, name):
        """The node of that name (as OpenIGTLinkIF names incoming nodes by device name), created if absent."""
        n = slicer.mrmlScene.GetFirstNodeByName(name)
        if n is None or not n.IsA(class_name):
            n = slicer.mrmlScene.AddNewNodeByClass(class_name, name)
        return n

    def calibration_node(self):
        return self.node("vtkMRMLMTFNCalibrationNode", "MTFNCalibration")

    def matrix_to_parent(self, transform_node):
        m = vtk.vtkMatrix4x4()
        transform_node.GetMatrixTransformToParent(m)
        return m

    # ---- 1. PlusServer
    def connect(self, host, port):
        connector = self.node("vtkMRMLIGTLConnectorNode", CONNECTOR_NAME)
        connector.SetTypeClient(host, int(port))
        if connector.Start() != 1:
            raise RuntimeError("cannot start the OpenIGTLink connection to %s:%d" % (host, port))
        return connector.GetState() == slicer.vtkMRMLIGTLConnectorNode.StateConnected

    # ---- 3. tracker calibration
    def new_calibration_session(self, pyramid_path=None, tip_in_stylus=None):
        # The spheres at their nominal place in the pyramid definition; where a CT of the pyramid
        # on the frame exists, the engine locates them there (mtfn calibrate-tracker), which is
        # what a clinical calibration should use.
        import json
        here = os.path.dirname(self.default_frame_path()) if self.default_frame_path() else ""
        pyramid_path = pyramid_path or os.path.join(here, "..", "Phantoms", "Pyramid13.pyramid.json")
        with open(pyramid_path) as f:
            spheres = sorted(json.load(f)["spheres"], key=lambda s: s["id"])
        if tip_in_stylus is None:
            tip = slicer.mrmlScene.GetFirstNodeByName("StylusTipToStylus")
            tip_in_stylus = array_from_matrix(self.matrix_to_parent(tip))[:3, 3] if tip else [0.0, 0.0, 0.0]
        return calibration.TrackerCalibrationSession([s["id"] for s in spheres], [s["center"] for s in spheres],
                                                     tip_in_stylus)

    def calibrate_tracker(self, session):
        def numpy_to_points(a):
            points = vtk.vtkPoints()
            for p in np.asarray(a, dtype=float):
                points.InsertNextPoint(*p)
            return points
        T, fre, fl = session.calibrate(slicer, numpy_to_points)
        self.tracker_to_fg = T
        node = self.calibration_node()
        node.SetTrackerToFG(matrix_from_array(T))
        node.SetTrackerCalibrationFREMm(fre)
        node.SetTrackerCalibrationPointCount(len(session.points))
        self.node("vtkMRMLLinearTransformNode", "TrackerToFG").SetMatrixTransformToParent(matrix_from_array(T))
        return fre, fl

    # ---- 4. each shot
    def line_integral(self, volume_node):
        """The fluoro volume's image as the engine's line-integral image: attenuating dark,
        I0 the image maximum (the Plus monitor grab's display domain)."""
        if volume_node is None:
            raise RuntimeError("choose the fluoro image (Image_Reference)")
        out = vtk.vtkImageData()
        conv = slicer.vtkMTFNFluoroImage()
        engine_check(conv, conv.ToLineIntegral(volume_node.GetImageData(), out))
        return out

    def estimate_pose(self, fluoro_node, frame_path):
        image = self.line_integral(fluoro_node)
        if self.frame is None:
            self.frame = slicer.vtkMTFNFrameDefinition()
            engine_check(self.frame, self.frame.ReadJSON(frame_path))
        node = self.calibration_node()
        if node.GetImageSize()[0] == 0:  # no C-arm calibration yet: the image's own size
            w, h, _ = image.GetDimensions()
            node.SetImageSize(w, h)
        self.camera.SetImageSize(*node.GetImageSize())
        self.camera.SetPixelSpacing(*node.GetPixelSpacing())
        self.camera.SetSID(node.GetSID())
        pose = slicer.vtkMTFNCArmPoseEstimator()
        pose.SetInputImage(image)
        pose.SetCamera(self.camera)
        pose.SetFrame(self.frame)
        if self.pose is not None:
            pose.SetPriorFGToSource(self.pose.GetFGToSource())
        engine_check(pose, pose.Estimate())
        self.pose = pose
        node.SetFGToSource(pose.GetFGToSource())
        node.SetProjectionMatrix(pose.GetProjectionMatrix())
        return pose

    def flags_of(self, pose):
        names = vtk.vtkStringArray()
        pose.GetFlags(names)
        return [names.GetValue(i) for i in range(names.GetNumberOfValues())]

    # ---- 5. registration
    def register(self, ct_node, fluoro_node, initial_patient_to_fg=None, progress=None):
        if ct_node is None or self.pose is None:
            raise RuntimeError("load the CT and estimate the C-arm pose first")
        ijk_to_ras = vtk.vtkMatrix4x4()
        ct_node.GetIJKToRASMatrix(ijk_to_ras)
        reg = slicer.vtkMTFNRegistration()
        reg.SetFixedImage(self.line_integral(fluoro_node))
        reg.SetCTImage(ct_node.GetImageData())
        reg.SetIJKToLPSMatrix(matrix_from_array(frames.ijk_to_lps(array_from_matrix(ijk_to_ras))))
        reg.SetCamera(self.camera)
        fg_to_source = array_from_matrix(self.pose.GetFGToSource())
        if initial_patient_to_fg is None:
            init = slicer.mrmlScene.GetFirstNodeByName("PatientToFG")
            if init is None:
                raise RuntimeError("no PatientToFG transform (the patient's initial pose on the frame)")
            initial_patient_to_fg = array_from_matrix(self.matrix_to_parent(init))
        reg.SetInitialPatientToSource(matrix_from_array(fg_to_source @ initial_patient_to_fg))
        if progress is not None:
            reg.AddObserver(vtk.vtkCommand.ProgressEvent, lambda caller, event: progress(caller.GetProgress()))
        self.registration = reg
        try:
            engine_check(reg, reg.Run())
        finally:
            self.registration = None
        self.patient_to_source = array_from_matrix(reg.GetPatientToSource())
        node = self.node("vtkMRMLMTFNRegistrationNode", "MTFNRegistration")
        node.SetStatus(node.StatusOk)
        node.SetSimilarityCost(reg.GetCost())
        node.SetEvaluations(reg.GetEvaluations())
        self.update_hierarchy()
        return reg

    def cancel_registration(self):
        if self.registration is not None and hasattr(self.registration, "Cancel"):
            self.registration.Cancel()

    # ---- 6. navigation
    def update_hierarchy(self):
        """Tool -> Tracker -> FG -> Patient (RAS): ToolToTracker nodes come from Plus; above
        them TrackerToFG and FGToPatient (S T_FG^Patient)."""
        if self.tracker_to_fg is None or self.pose is None or self.patient_to_source is None:
            return None
        m = frames.hierarchy_matrices(self.tracker_to_fg, array_from_matrix(self.pose.GetFGToSource()),
                                      self.patient_to_source)
        fg_to_patient = self.node("vtkMRMLLinearTransformNode", "FGToPatient")
        fg_to_patient.SetMatrixTransformToParent(matrix_from_array(m["FGToPatientRAS"]))
        tracker_to_fg = self.node("vtkMRMLLinearTransformNode", "TrackerToFG")
        tracker_to_fg.SetMatrixTransformToParent(matrix_from_array(m["TrackerToFG"]))
        tracker_to_fg.SetAndObserveTransformNodeID(fg_to_patient.GetID())
        return tracker_to_fg

    def tip_in_needle(self):
        tip = slicer.mrmlScene.GetFirstNodeByName("NeedleTipToNeedle")
        return array_from_matrix(self.matrix_to_parent(tip))[:3, 3] if tip else np.zeros(3)

    def initial_patient_to_fg(self):
        """T_Patient^FG to navigate from: the last registration's, else the PatientToFG node."""
        if self.patient_to_source is not None and self.pose is not None:
            return frames.invert_rigid(array_from_matrix(self.pose.GetFGToSource())) @ self.patient_to_source
        init = slicer.mrmlScene.GetFirstNodeByName("PatientToFG")
        if init is None:
            raise RuntimeError("register first, or give a PatientToFG transform (the patient's pose on the frame)")
        return array_from_matrix(self.matrix_to_parent(init))

    def start_navigation(self, needle_node, fluoro_node, ct_node=None, follow_tip=True, monitor_gamma=1.0):
        """The engine's live session (slicer.vtkMTFNNavigationSession) fed from the nodes that
        OpenIGTLinkIF updates: the needle's and the reference's ToolToTracker, the monitor
        image. Each new shot gets its pose (and, with a CT, its registration) on the engine's
        worker; refresh_navigation() shows the latest state. The needle model moves with the
        hierarchy Tool -> Tracker -> FG -> Patient, whose top the session's shots update."""
        if self.tracker_to_fg is None or self.frame is None:
            raise RuntimeError("calibrate the tracker and estimate a pose first (the frame and camera are needed)")
        if fluoro_node is None:
            raise RuntimeError("choose the fluoro image (Image_Reference)")
        self.stop_navigation()
        ct_image, ijk_to_lps = None, None
        if ct_node is not None:
            ijk_to_ras = vtk.vtkMatrix4x4()
            ct_node.GetIJKToRASMatrix(ijk_to_ras)
            ct_image, ijk_to_lps = ct_node.GetImageData(), frames.ijk_to_lps(array_from_matrix(ijk_to_ras))
        session = navigation.configure(slicer.vtkMTFNNavigationSession(), self.camera, self.frame, self.tracker_to_fg,
                                       self.initial_patient_to_fg(), tip_in_tool=self.tip_in_needle(),
                                       ct_image=ct_image, ijk_to_lps=ijk_to_lps, monitor_gamma=monitor_gamma)
        feeder = navigation.SessionFeeder(session)
        # One local monotonic clock for all inputs: OpenIGTLinkIF's nodes do not carry the
        # sender's timestamps, and the session compares the inputs' times only with each other.
        reference = slicer.mrmlScene.GetFirstNodeByName(REFERENCE_NAME)
        observed = [(needle_node, slicer.vtkMRMLTransformNode.TransformModifiedEvent,
                     lambda caller, event: feeder.tool(array_from_matrix(self.matrix_to_parent(caller)), time.monotonic())),
                    (fluoro_node, slicer.vtkMRMLVolumeNode.ImageDataModifiedEvent,
                     lambda caller, event: feeder.frame(caller.GetImageData(), time.monotonic()))]
        if reference is not None:
            observed.append((reference, slicer.vtkMRMLTransformNode.TransformModifiedEvent,
                             lambda caller, event: feeder.reference(array_from_matrix(self.matrix_to_parent(caller)),
                                                                    time.monotonic())))
        tags = [(node, node.AddObserver(event, callback)) for node, event, callback in observed]
        tracker_to_fg = self.node("vtkMRMLLinearTransformNode", "TrackerToFG")
        tracker_to_fg.SetMatrixTransformToParent(matrix_from_array(self.tracker_to_fg))
        fg_to_patient = self.node("vtkMRMLLinearTransformNode", "FGToPatient")
        tracker_to_fg.SetAndObserveTransformNodeID(fg_to_patient.GetID())
        needle_node.SetAndObserveTransformNodeID(tracker_to_fg.GetID())
        self.nav = {"session": session, "feeder": feeder, "tags": tags, "fluoro": fluoro_node,
                    "fg_to_patient": fg_to_patient, "follow_tip": follow_tip, "shot": None}
        feeder.frame(fluoro_node.GetImageData(), time.monotonic())  # the image already shown may be a shot
        return session

    def navigating(self):
        return self.nav is not None

    def stop_navigation(self):
        if self.nav is None:
            return
        for node, tag in self.nav["tags"]:
            node.RemoveObserver(tag)
        self.nav["session"].Stop()
        self.nav = None

    def refresh_navigation(self):
        """The session's state as of now, shown: FG -> Patient of the shot in use (the needle
        model follows through the hierarchy), the needle over the fluoro image, and the slice
        views through the tip."""
        if self.nav is None:
            raise navigation.NavigationError("navigation is not running")
        view = self.nav["feeder"].update()
        if not view.have_calibration:
            return view
        if view.fg_to_patient_ras is not None and view.shot != self.nav["shot"]:
            self.nav["fg_to_patient"].SetMatrixTransformToParent(matrix_from_array(view.fg_to_patient_ras))
            self.nav["shot"] = view.shot
        if view.overlay_in_front:
            ijk_to_ras = vtk.vtkMatrix4x4()
            self.nav["fluoro"].GetIJKToRASMatrix(ijk_to_ras)
            line = self.node("vtkMRMLMarkupsLineNode", "Needle2D")
            ras = frames.pixels_to_ras(array_from_matrix(ijk_to_ras), [view.overlay_tip_px, view.overlay_shaft_px])
            line.RemoveAllControlPoints()
            for p in ras:
                line.AddControlPoint(vtk.vtkVector3d(*p))
        if self.nav["follow_tip"]:
            layout = slicer.app.layoutManager()
            for plane, name in navigation.SLICE_VIEWS.items():
                widget = layout.sliceWidget(name) if layout else None
                if widget is None or plane not in view.slice_to_ras:
                    continue
                slice_node = widget.mrmlSliceNode()
                slice_node.GetSliceToRAS().DeepCopy(matrix_from_array(view.slice_to_ras[plane]))
                slice_node.UpdateMatrices()
        return view


class MTFluoroNavTest(ScriptedLoadableModuleTest):
    """The workflow on synthetic data, without a network: a phantom CT, a simulated shot with
    the frame, the pose, a tracker calibration from synthetic stylus poses, the registration
    and the transform hierarchy."""

    def setUp(self):
        slicer.mrmlScene.Clear()

    def runTest(self):
        self.setUp()
        self.test_workflow()

    def test_workflow(self):
        self.delayDisplay("MTFluoroNav workflow on synthetic data")
        logic = MTFluoroNavLogic()
        # CT: a water torso with bone blocks (LPS geometry given to the engine through IJK-to-RAS).
        k, j, i = np.meshgrid(np.arange(40), np.arange(36), np.arange(50), indexing="ij")
        hu = np.full(i.shape, -1000, dtype=np.int16)
        hu[((i - 24.5) / 22.0) ** 2 + ((j - 17.5) / 15.0) ** 2 <= 1] = 30
        for n, kc in enumerate(range(4, 38, 7)):
            hu[(abs(i - 25 - n) <= 3) & (abs(j - 23) <= 3) & (abs(k - kc) <= 2)] = 800 + 80 * n
        ct_node = slicer.util.addVolumeFromArray(hu, ijkToRAS=[[-4, 0, 0, 98], [0, -4, 0, 70], [0, 0, 4, -78], [0, 0, 0, 1]],
                                                 name="CT")
        ct = vtk.vtkImageData()
        ct.DeepCopy(ct_node.GetImageData())
        ijk_to_ras = vtk.vtkMatrix4x4()
        ct_node.GetIJKToRASMatrix(ijk_to_ras)
        # A shot of it with the frame.
        node = logic.calibration_node()
        node.SetImageSize(1017, 1017)
        node.SetPixelSpacing(0.29, 0.29)
        node.SetSID(1000)
        logic.camera.SetImageSize(1017, 1017)
        logic.camera.SetPixelSpacing(0.29, 0.29)
        logic.camera.SetSID(1000)
        frame = slicer.vtkMTFNFrameDefinition()
        self.assertTrue(frame.ReadJSON(logic.default_frame_path()))
        sim = slicer.vtkMTFNFluoroSimulator()
        sim.SetCTImage(ct)
        sim.SetIJKToLPSMatrix(matrix_from_array(frames.ijk_to_lps(array_from_matrix(ijk_to_ras))))
        sim.SetCamera(logic.camera)
        sim.SetFrame(frame)
        self.assertTrue(sim.SetPosesFromAngles(10, -5, 600, 170))
        self.assertTrue(sim.Simulate())
        counts = vtk.vtkImageData()
        sim.GetCounts(counts)
        fluoro = slicer.mrmlScene.AddNewNodeByClass("vtkMRMLScalarVolumeNode", devices.IMAGE_REFERENCE)
        fluoro.SetAndObserveImageData(counts)
        pose = logic.estimate_pose(fluoro, logic.default_frame_path())
        self.assertGreaterEqual(pose.GetNumberOfMatchedFiducials(), 10)
        truth_fg = array_from_matrix(sim.GetFGToSource())
        truth_patient = array_from_matrix(sim.GetPatientToSource())
        patient_to_fg = np.linalg.inv(truth_fg) @ truth_patient
        patient_to_fg[:3, 3] += [2.0, -2.0, 1.0]
        reg = logic.register(ct_node, fluoro, initial_patient_to_fg=patient_to_fg)
        self.assertLess(reg.GetCost(), reg.GetInitialCost())
        self.assertLess(np.linalg.norm(array_from_matrix(reg.GetPatientToSource())[:3, 3] - truth_patient[:3, 3]), 2.0)
        # Tracker calibration from synthetic stylus poses, then the hierarchy.
        session = logic.new_calibration_session(tip_in_stylus=[0.0, 0.0, 120.0])
        tracker_to_fg = np.eye(4)
        tracker_to_fg[:3, 3] = [100.0, -200.0, 50.0]
        for n in range(len(session.ids)):
            stylus = np.eye(4)
            stylus[:3, 3] = np.linalg.inv(tracker_to_fg)[:3, :3] @ session.fg[n] + \
                np.linalg.inv(tracker_to_fg)[:3, 3] - [0.0, 0.0, 120.0]
            session.collect(stylus)
        fre, _ = logic.calibrate_tracker(session)
        self.assertLess(fre, 0.01)
        self.assertIsNotNone(logic.update_hierarchy())
        # Live navigation on the shot, fed without a network: the monitor shows the shot
        # (8 bits, I0 = the brightest pixel), the needle's transform node moves.
        from vtk.util import numpy_support
        w, h, _ = counts.GetDimensions()
        c = numpy_support.vtk_to_numpy(counts.GetPointData().GetScalars()).reshape(h, w).astype(float)
        monitor = slicer.mrmlScene.AddNewNodeByClass("vtkMRMLScalarVolumeNode", "Monitor")
        slicer.util.updateVolumeFromArray(monitor, np.round(255 * c / c.max()).astype(np.uint8)[np.newaxis])
        needle = slicer.mrmlScene.AddNewNodeByClass("vtkMRMLLinearTransformNode", "NeedleToTracker")
        logic.patient_to_source = truth_patient
        logic.pose = pose
        session = logic.start_navigation(needle, monitor, follow_tip=False)
        self.assertTrue(session.WaitIdle(60))
        tool_to_tracker = np.eye(4)
        tool_to_tracker[:3, 3] = [5.0, -3.0, 40.0]
        needle.SetMatrixTransformToParent(matrix_from_array(tool_to_tracker))
        view = logic.refresh_navigation()
        self.assertTrue(view.have_calibration)
        patient_to_fg = np.linalg.inv(array_from_matrix(pose.GetFGToSource())) @ truth_patient
        expected = np.linalg.inv(patient_to_fg) @ logic.tracker_to_fg @ tool_to_tracker @ [0, 0, 0, 1.0]
        np.testing.assert_allclose(view.tip_lps, expected[:3], atol=1e-3)
        logic.stop_navigation()
        self.delayDisplay("Workflow passed")
