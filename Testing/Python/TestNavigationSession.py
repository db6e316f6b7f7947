"""A navigation session fed from `mtfn serve` over loopback: `mtfn simulate-session` records
a needle moving along a planned path and a monitor showing two X-ray shots, `mtfn serve`
replays it on a free port, and vtkMTFNOpenIGTLinkFeed polls it into vtkMTFNNavigationSession.

Oracles: the tip in the CT against the simulated truth (without a CT the C-arm pose cancels
out of Eq. 2, so only OpenIGTLink's float32 matrices separate them); the overlay tip against
the truth's projection through the shot's true pose (Eq. 1, through the pose the session
estimated from the fiducials); each shot's pose against the truth; the reslice planes
through the tip in their display orientation (and the panel's SliceToRAS of them); the
flags, each one the panel can word (MTFluoroNavLib/flags.py); stale_tool once the replay has
ended. Bounded in time; the server is stopped on every path out."""
import json
import os
import re
import subprocess
import sys
import time
import unittest

import numpy as np
from vtkmodules.vtkCommonDataModel import vtkImageData

import mtfluoronav as mt
from mtfn_test_support import CLI, SOURCE_DIR, TempDirTestCase, run_cli, run_tests

sys.path.insert(0, os.path.join(SOURCE_DIR, "MTFluoroNav"))
from MTFluoroNavLib import flags as flagwords  # noqa: E402
from MTFluoroNavLib import frames, navigation  # noqa: E402

FRAME = os.path.join(SOURCE_DIR, "Resources", "Frames", "MountingFrame19.frame.json")
GUIDE = os.path.join(SOURCE_DIR, "Docs", "Python.md")
DEADLINE_S = 60  # the whole live part; the replay itself lasts 6 s


class Server:
    """`mtfn serve` as a child process on a port it picks (--port 0); stopped on exit, even
    when the test fails."""

    def __init__(self, recording):
        self.process = subprocess.Popen([CLI, "serve", recording, "--port", "0", "--wait-for-client"],
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.port = None
        end = time.monotonic() + 20
        lines = []
        while self.port is None and time.monotonic() < end:
            line = self.process.stderr.readline()
            if not line:
                break
            lines.append(line)
            m = re.search(r"listening on [0-9.]+:(\d+)", line)
            if m:
                self.port = int(m.group(1))
        if self.port is None:
            self.stop()
            raise AssertionError("mtfn serve did not say its port:\n" + "".join(lines))

    def stop(self):
        if self.process.poll() is None:
            self.process.terminate()  # SIGTERM: serve stops its replay and closes the connections
            try:
                self.process.wait(10)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process.stderr.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def truth_tip(truth, timestamp):
    n = truth["needle"]
    entry, target = np.array(n["entry_ct_mm"]), np.array(n["target_ct_mm"])
    s = np.clip((timestamp - truth["first_timestamp"] - n["insert_start_s"]) /
                (n["insert_end_s"] - n["insert_start_s"]), 0.0, 1.0)
    return entry + s * (target - entry)


def rotation_deg(A, B):
    R = A[:3, :3].T @ B[:3, :3]
    return np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1)))


class NavigationSessionTest(TempDirTestCase):
    @classmethod
    def setUpClass(cls):
        import tempfile
        cls._dir = tempfile.TemporaryDirectory(prefix="mtfn-nav-")
        d = cls._dir.name
        cls.ct = os.path.join(d, "torso.nrrd")
        run_cli("phantom", "torso", "--size", 60, 46, 120, "--spacing", 5, 5, 3.4, "--out", cls.ct)
        cls.out = os.path.join(d, "session")
        run_cli("simulate-session", "--ct", cls.ct, "--out", cls.out, "--duration", 6, "--shots", 0, 2,
                "--shot-primary", 0, 12, "--insert-start", 0.5, "--insert-end", 5)
        with open(os.path.join(cls.out, "session.json")) as f:
            cls.truth = json.load(f)

    @classmethod
    def tearDownClass(cls):
        cls._dir.cleanup()

    def new_session(self):
        t = self.truth
        camera = mt.vtkMTFNCArmCamera()
        camera.ReadJSON(os.path.join(self.out, "shot_0", "carm.json"))
        frame = mt.vtkMTFNFrameDefinition()
        frame.ReadJSON(FRAME)
        session = mt.vtkMTFNNavigationSession()
        navigation.configure(session, camera, frame, np.array(t["TrackerToFG"]), np.array(t["PatientToFG"]),
                             target_lps=t["needle"]["target_ct_mm"], monitor_i0=t["monitor"]["i0"],
                             monitor_gamma=t["monitor"]["gamma"])
        return session, camera

    def test_live_session_from_mtfn_serve(self):
        session, camera = self.new_session()
        self.assertTrue(session.HasFlag("no_shot") and session.HasFlag("no_tool"), session.GetFlag(0))
        feed = mt.vtkMTFNOpenIGTLinkFeed()
        feed.SetSession(session)
        samples, new_shots, flags_seen = [], 0, set()
        with Server(os.path.join(self.out, "session.igs.mha")) as server:
            try:
                feed.Connect("127.0.0.1", server.port)
                end = time.monotonic() + DEADLINE_S
                # Until the replay is over and the worker has finished both shots.
                while time.monotonic() < end:
                    feed.Poll()
                    new_shots += feed.GetPolledNewShot()
                    if feed.GetPolledTool():
                        flags_seen.update(navigation.view_of(session).flags)
                        if session.GetHaveCalibration() and not session.HasFlag("registration_pending"):
                            samples.append((session.GetToolSenderTime(), session.GetShotIndex(),
                                            np.array(session.GetTip()), np.array(session.GetOverlayTip()),
                                            navigation.view_of(session)))
                    if server.process.poll() is not None and not session.GetBusy():
                        break
                    time.sleep(0.002)
                self.assertIsNotNone(server.process.poll(), "the replay did not end within %d s" % DEADLINE_S)
                self.assertEqual(server.process.returncode, 0)
                self.assertGreater(feed.GetNumberOfMessages(), 100)
                self.assertEqual(feed.GetNumberOfBadMessages(), 0)
                # The tool has not moved for longer than StaleSeconds: the flag says so.
                time.sleep(session.GetStaleSeconds() + 0.2)
                feed.Poll()
                self.assertTrue(session.HasFlag("stale_tool"), [session.GetFlag(i) for i in range(session.GetNumberOfFlags())])
                flags_seen.update(navigation.view_of(session).flags)
            finally:
                feed.Disconnect()
        self.assertFalse(feed.GetConnected())
        self.assertEqual(new_shots, 2, "two X-ray shots in the recording")

        # Each shot's pose from the fiducials against the truth.
        self.assertEqual(session.GetNumberOfShotReports(), 2)
        for i in range(2):
            k = session.GetShotReportIndex(i)
            self.assertTrue(session.GetShotReportPoseOk(i), "shot %d" % k)
            self.assertGreaterEqual(session.GetShotReportFiducials(i), 10)
            m = mt.numpy_to_matrix(np.eye(4))
            session.GetShotReportFGToSource(i, m)
            # Through the torso about 11 of the 19 fiducials show on the 512-px, 8-bit monitor:
            # measured 0.2 and 1.1 degrees.
            truth = np.array(self.truth["shots"][k]["FGToSource"])
            self.assertLess(rotation_deg(mt.matrix_to_numpy(m), truth), 2.0, "shot %d" % k)

        # The tip (Eq. 2) and the overlay (Eq. 1) against the truth, on both shots.
        self.assertGreater(len(samples), 40)
        self.assertEqual({s[1] for s in samples}, {0, 1})
        # Eq. 1 exactly on the session's own calibration (the shot's P applied to the true tip
        # in FG), and the calibration's accuracy: the true tip through the true pose.
        P = {}
        for i in range(session.GetNumberOfShotReports()):
            m = mt.numpy_to_matrix(np.eye(4))
            session.GetShotReportProjectionMatrix(i, m)
            P[session.GetShotReportIndex(i)] = mt.matrix_to_numpy(m)[:3]
        patient_to_fg = np.array(self.truth["PatientToFG"])
        worst_3d, worst_eq1 = 0.0, 0.0
        worst_2d = {0: 0.0, 1: 0.0}
        for t, shot, tip, overlay, _ in samples:
            true_tip = truth_tip(self.truth, t)
            worst_3d = max(worst_3d, np.linalg.norm(tip - true_tip))
            h = P[shot] @ (patient_to_fg @ np.append(true_tip, 1))
            worst_eq1 = max(worst_eq1, np.linalg.norm(overlay - h[:2] / h[2]))
            uv = [0.0, 0.0]
            camera.ProjectPoint(mt.numpy_to_matrix(np.array(self.truth["shots"][shot]["PatientToSource"])),
                                list(true_tip), uv)
            worst_2d[shot] = max(worst_2d[shot], np.linalg.norm(overlay - uv))
        print("worst tip error %.2g mm (3D); overlay %.2g px from the shot's P, %.2f / %.2f px from the truth (shots 0 / 1)"
              % (worst_3d, worst_eq1, worst_2d[0], worst_2d[1]))
        self.assertLess(worst_3d, 0.01, "tip in the CT off the truth (mm)")
        self.assertLess(worst_eq1, 0.01, "overlay tip off Eq. 1 on the shot's P (px)")
        # The calibration's own accuracy is the pose's (tested in Testing/Cxx); through this
        # torso about 11 of the 19 fiducials show on the 512-px, 8-bit monitor, and the tip lies
        # some 200 mm above the frame: measured 2.9 and 8.9 px. The bound catches what the
        # binding could get wrong (a flipped or transposed image, the wrong frame: tens of px).
        self.assertLess(max(worst_2d.values()), 15.0, "overlay tip off the truth's projection (px of 0.58 mm)")
        # The needle moved: the samples span the path.
        tips = np.array([s[2] for s in samples])
        n = self.truth["needle"]
        self.assertGreater(np.ptp(tips, axis=0).max(), 0.5 * np.abs(np.subtract(n["target_ct_mm"], n["entry_ct_mm"])).max())

        # The last sample: target distance, reslice planes through the tip, the panel's view.
        t, shot, tip, overlay, view = samples[-1]
        self.assertAlmostEqual(view.target_distance_mm, np.linalg.norm(tip - np.array(n["target_ct_mm"])), places=6)
        np.testing.assert_allclose(view.tip_ras, frames.S[:3, :3] @ tip, atol=1e-9)
        np.testing.assert_allclose(view.tool_to_ras @ [0, 0, 0, 1], np.append(frames.S[:3, :3] @ tip, 1), atol=1e-4)
        axial = view.slice_to_ras["axial"]
        np.testing.assert_allclose(axial[:3, 0], [-1, 0, 0], atol=1e-12)  # screen right = patient's left
        np.testing.assert_allclose(axial[:3, 1], [0, 1, 0], atol=1e-12)   # screen up = anterior
        np.testing.assert_allclose(axial[:3, 3], view.tip_ras, atol=1e-9)
        for name, M in view.slice_to_ras.items():
            np.testing.assert_allclose(M[:3, :3].T @ M[:3, :3], np.eye(3), atol=1e-9, err_msg=name)
            self.assertAlmostEqual(np.linalg.det(M[:3, :3]), 1.0, places=9)
        needle_dir_ras = frames.S[:3, :3] @ np.array(session.GetDirection())
        self.assertLess(abs(view.slice_to_ras["needle"][:3, 2] @ needle_dir_ras), 1e-9, "the needle lies in its plane")
        # The hierarchy's top from the shot in use: Tool -> ... -> Patient RAS reaches the tip.
        self.assertIsNotNone(view.fg_to_patient_ras)

        # Every flag seen has plain words in the panel.
        self.assertIn("no_shot", flags_seen)
        self.assertIn("stale_tool", flags_seen)
        for f in flags_seen:
            self.assertIn(f, flagwords.FLAGS, "a flag the panel cannot word")

        # The roadmap of the shot in use with the needle drawn.
        rgb = vtkImageData()
        session.DrawRoadmap(rgb)
        a = mt.image_to_numpy(rgb)
        self.assertEqual(a.shape[:2], (camera.GetImageSize()[1], camera.GetImageSize()[0]))
        coloured = np.abs(a[..., 0].astype(int) - a[..., 1]) + np.abs(a[..., 1].astype(int) - a[..., 2])
        self.assertGreater(int((coloured > 30).sum()), 20, "no needle drawn")
        session.Stop()
        self.assertFalse(session.GetStarted())

    def test_python_guide_navigation(self):
        """Docs/Python.md's live-navigation blocks run as written, against a replay."""
        with open(GUIDE) as f:
            blocks = re.findall(r"```python navigation\n(.*?)```", f.read(), re.S)
        self.assertGreaterEqual(len(blocks), 4)
        ns = {"SESSION_DIR": self.out, "FRAME_PATH": FRAME}
        with Server(os.path.join(self.out, "session.igs.mha")) as server:
            ns["PORT"] = server.port
            try:
                for n, block in enumerate(blocks):
                    exec(compile(block, "%s, navigation block %d" % (GUIDE, n + 1), "exec"), ns)
            finally:
                if "feed" in ns:
                    ns["feed"].Disconnect()
        self.assertEqual(len(ns["tips"]), 40)
        for t, tip in ns["tips"]:
            self.assertLess(np.linalg.norm(tip - truth_tip(self.truth, t)), 0.01)
        tip = ns["tool_to_patient"] @ [0, 0, 0, 1.0]
        np.testing.assert_allclose(tip[:3], ns["tips"][-1][1], atol=1e-9)
        np.testing.assert_allclose(ns["axial"], ns["tips"][-1][1], atol=1e-9)
        self.assertAlmostEqual(ns["distance"], np.linalg.norm(tip[:3] - self.truth["needle"]["target_ct_mm"]), places=6)
        self.assertTrue(0 <= ns["u"] < 512 and 0 <= ns["v"] < 512, (ns["u"], ns["v"]))
        for f in ns["flags"]:
            self.assertIn(f, flagwords.FLAGS)
        ns["session"].Stop()

    def test_errors_are_exceptions(self):
        feed = mt.vtkMTFNOpenIGTLinkFeed()
        with self.assertRaisesRegex(mt.InputError, "no Session"):
            feed.Poll()
        session = mt.vtkMTFNNavigationSession()
        feed.SetSession(session)
        with self.assertRaisesRegex(mt.InputError, "not started"):
            feed.Poll()
        with self.assertRaisesRegex(mt.InputError, "port"):
            feed.Connect("127.0.0.1", 0)
        with self.assertRaisesRegex(mt.InputError, "Camera"):
            session.Start()
        with self.assertRaisesRegex(mt.InputError, "Start"):
            session.AddToolSample(mt.numpy_to_matrix(np.eye(4)), "OK", 0.0)
        session, _ = self.new_session()
        scaled = np.diag([1.1, 1.0, 1.0, 1.0])
        with self.assertRaisesRegex(mt.InputError, "not rigid"):
            session.AddToolSample(mt.numpy_to_matrix(scaled), "OK", 0.0)
        with self.assertRaisesRegex(navigation.NavigationError, "Start"):
            navigation.SessionFeeder(mt.vtkMTFN.vtkMTFNNavigationSession()).tool(scaled, 0.0)
        # A sample the tracker marks invalid is navigated, flagged.
        session.AddToolSample(mt.numpy_to_matrix(np.eye(4)), "MISSING", 0.0)
        self.assertTrue(session.HasFlag("tool_not_ok"))
        # A connection to a port nobody listens on: Connect returns, the client keeps trying.
        feed = mt.vtkMTFNOpenIGTLinkFeed()
        feed.SetSession(session)
        feed.Connect("127.0.0.1", 9)
        feed.Poll()
        self.assertFalse(feed.GetConnected())
        feed.Disconnect()


if __name__ == "__main__":
    run_tests()
