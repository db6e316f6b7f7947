"""The Slicer-free part of the MTFluoroNav scripted module: frame and transform arithmetic,
OpenIGTLink device names, the flags in plain words, the tracker-calibration session and the
workflow's state. Nothing here imports slicer, qt or ctk, so all of it is tested in plain
Python (Testing/Python/TestModuleLogic.py); the panel (MTFluoroNav.py) only wires it to MRML."""
