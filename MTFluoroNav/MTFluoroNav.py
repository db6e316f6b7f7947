"""MTFluoroNav scripted module: the workflow panel of magnetic-tracking-assisted,
fluoroscopy-guided navigation. The panel is thin: every computation lives in the
MTFluoroNavEngine logic (C++), so it can be tested without Slicer."""
import slicer
from slicer.ScriptedLoadableModule import (ScriptedLoadableModule, ScriptedLoadableModuleLogic,
                                           ScriptedLoadableModuleWidget)


class MTFluoroNav(ScriptedLoadableModule):
    def __init__(self, parent):
        ScriptedLoadableModule.__init__(self, parent)
        self.parent.title = "MTFluoroNav"
        self.parent.categories = ["IGT"]
        self.parent.dependencies = []
        self.parent.contributors = ["MTFluoroNav team"]
        self.parent.helpText = ("Navigation with a magnetic tracker and a C-arm: C-arm pose from the "
                                "mounting frame's fiducials, fluoro-CT registration, 2D and 3D needle guidance.")
        self.parent.acknowledgementText = "Method after Xing et al. (Robarts Research Institute / NDI)."


class MTFluoroNavWidget(ScriptedLoadableModuleWidget):
    def setup(self):
        ScriptedLoadableModuleWidget.setup(self)
        self.logic = MTFluoroNavLogic()
        self.layout.addStretch(1)


class MTFluoroNavLogic(ScriptedLoadableModuleLogic):
    pass
