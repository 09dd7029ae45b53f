# FFC workbench (ffc-cad): GUI initialisation (FreeCAD 0.20 style).
import os

import FreeCAD
import FreeCADGui


class FFCWorkbench(FreeCADGui.Workbench):
    """Classify free-form features (boss / rib / other) with the ffc command line tool."""

    MenuText = "FFC"
    ToolTip = "Free-form feature classification (boss / rib / other) for FE meshing, via the ffc CLI"

    def __init__(self):
        import ffc_workbench

        here = os.path.dirname(os.path.abspath(ffc_workbench.__file__))
        self.__class__.Icon = os.path.join(os.path.dirname(here), "Resources", "icons", "FFCWorkbench.svg")

    def Initialize(self):
        from ffc_workbench import commands

        commands.register()
        commands.install_guard()
        self.appendToolbar("FFC", commands.TOOLBAR)
        self.appendMenu("FFC", commands.MENU)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def ContextMenu(self, recipient):
        from ffc_workbench import commands

        self.appendContextMenu("FFC", [c for c in commands.MENU if c != "Separator"][:10])

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(FFCWorkbench())
