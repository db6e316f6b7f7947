# Qt widgets of the MTFluoroNav panel (Slicer mode only). Filled by the issues that add them.
