# MRML nodes of MTFluoroNav (Slicer mode only): calibration, registration parameters and
# results stored in the scene. Filled by the issues that add those nodes.
