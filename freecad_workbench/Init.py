# FFC workbench (ffc-cad): non-GUI initialisation, run by FreeCAD and freecadcmd at start-up.
# Registers the workbench's FreeCAD test modules, so `freecadcmd -t TestFFCLogic` (and
# `-t TestFFCCli`) and the Test workbench find them.
import FreeCAD

FreeCAD.__unit_test__ += ["TestFFCLogic", "TestFFCCli"]
