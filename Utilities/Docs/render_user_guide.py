"""Render the pictures of Docs/UserGuide.md from a simulated shot of the example CT:
the shot with the detected frame fiducials ringed, and the 2D roadmap
(the needle over the shot).

  PYTHONPATH=build/lib/python3/dist-packages /usr/bin/python3 Utilities/Docs/render_user_guide.py CT OUT_DIR
"""
import os
import sys

import numpy as np
from vtkmodules.util.numpy_support import numpy_to_vtk
from vtkmodules.vtkCommonCore import vtkPoints
from vtkmodules.vtkCommonDataModel import vtkImageData
from vtkmodules.vtkIOImage import vtkPNGWriter

import mtfluoronav as mt

HERE = os.path.dirname(os.path.abspath(__file__))
FRAME = os.path.join(HERE, "..", "..", "Resources", "Frames", "MountingFrame19.frame.json")


def write_png(rgb, path):
    """rgb: [v, u, 3] uint8, row 0 first; VTK's writer puts index row 0 at the bottom. Written at
    half resolution (2 x 2 block means): a picture for the guide, not data."""
    h, w = (rgb.shape[0] // 2) * 2, (rgb.shape[1] // 2) * 2
    rgb = rgb[:h, :w].reshape(h // 2, 2, w // 2, 2, 3).mean(axis=(1, 3)).astype(np.uint8)
    h, w, _ = rgb.shape
    image = vtkImageData()
    image.SetDimensions(w, h, 1)
    image.GetPointData().SetScalars(numpy_to_vtk(np.ascontiguousarray(rgb[::-1]).reshape(-1, 3), deep=True))
    writer = vtkPNGWriter()
    writer.SetFileName(path)
    writer.SetInputData(image)
    writer.Write()


def grey(line_integral):
    a = mt.image_to_numpy(line_integral)
    lo, hi = np.percentile(a, [1, 99])
    g = np.clip((hi - a) / max(hi - lo, 1e-6) * 255, 0, 255).astype(np.uint8)
    return np.repeat(g[..., None], 3, axis=2)


def main(ct_path, out):
    os.makedirs(out, exist_ok=True)
    ct = vtkImageData()
    mt.vtkMTFNImageIO().ReadVolume(ct_path, ct)
    camera = mt.vtkMTFNCArmCamera()
    camera.SetImageSize(1017, 1017)
    camera.SetPixelSpacing(0.29, 0.29)
    camera.SetSID(1000)
    frame = mt.vtkMTFNFrameDefinition()
    frame.ReadJSON(FRAME)
    sim = mt.vtkMTFNFluoroSimulator()
    sim.SetCTImage(ct)
    sim.SetCamera(camera)
    sim.SetFrame(frame)
    sim.SetPosesFromAngles(15, -10, 600, 170)
    sim.Simulate()
    shot = vtkImageData()
    sim.GetLineIntegral(shot)

    pose = mt.vtkMTFNCArmPoseEstimator()
    pose.SetInputImage(shot)
    pose.SetCamera(camera)
    pose.SetFrame(frame)
    pose.Estimate()
    picture = grey(shot)
    points = vtkPoints()
    pose.GetMatchedPoints(points)
    for u, v, _ in mt.points_to_numpy(points):  # a green ring on each matched fiducial
        yy, xx = np.ogrid[:picture.shape[0], :picture.shape[1]]
        ring = np.abs(np.hypot(xx - u, yy - v) - 12) < 1.5
        picture[ring] = (40, 220, 40)
    write_png(picture, os.path.join(out, "fiducials.png"))

    # A needle 40 mm above the frame, tilted, its tip over the spine: T_Tool^MT with the
    # tracker aligned with FG (T_MT^FG = identity, for the picture).
    tool_to_fg = np.eye(4)
    c, s = np.cos(0.5), np.sin(0.5)
    tool_to_fg[:3, :3] = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    tool_to_fg[:3, 3] = [10.0, 20.0, 190.0] - tool_to_fg[:3, :3] @ [0.0, 0.0, 150.0]
    roadmap = mt.vtkMTFNToolProjection()
    roadmap.SetProjectionMatrix(pose.GetProjectionMatrix())
    roadmap.SetTrackerToFG(mt.numpy_to_matrix(np.eye(4)))
    roadmap.SetToolToTracker(mt.numpy_to_matrix(tool_to_fg))
    roadmap.SetTipInTool(0.0, 0.0, 150.0)
    roadmap.SetShaftInTool(0.0, 0.0, 60.0)
    roadmap.Project()
    rgb = vtkImageData()
    roadmap.DrawRoadmap(shot, rgb)
    from vtkmodules.util.numpy_support import vtk_to_numpy
    a = vtk_to_numpy(rgb.GetPointData().GetScalars()).reshape(1017, 1017, 3)
    write_png(a, os.path.join(out, "roadmap.png"))
    print("matched", pose.GetNumberOfMatchedFiducials(), "fiducials; tip at", roadmap.GetTip())


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
