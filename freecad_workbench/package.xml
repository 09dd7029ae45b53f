<?xml version="1.0" encoding="UTF-8" standalone="no" ?>
<package format="1" xmlns="https://wiki.freecad.org/Package_Metadata">
  <name>FFC</name>
  <description>Free-form feature classification (boss / rib / other) on CAD models for FE meshing. Calls the ffc-cad command line tool (ffc) out of process; colours features by class, stores labels on the object, exports training sets and trains models.</description>
  <version>0.1.0</version>
  <date>2026-12-13</date>
  <maintainer email="ffc-cad@example.org">ffc-cad developers</maintainer>
  <license file="LICENSE">MIT</license>
  <url type="repository" branch="main">https://example.org/ffc-cad</url>
  <url type="readme">https://example.org/ffc-cad/blob/main/freecad_workbench/README.md</url>
  <icon>Resources/icons/FFCWorkbench.svg</icon>
  <freecadmin>0.20.2</freecadmin>
  <pythonmin>3.8</pythonmin>
  <!-- Inside FreeCAD only the standard library, Part and PySide are used. The ffc CLI (ffc-cad, its
       own venv with NumPy, SciPy, scikit-learn, OCP, gmsh) runs as a separate process, so no Python
       dependency is declared: the Addon Manager must not pip-install into FreeCAD's Python. -->
  <depend type="internal">Part</depend>
  <tag>classification</tag>
  <tag>FEM</tag>
  <tag>meshing</tag>
  <tag>machine learning</tag>
  <content>
    <workbench>
      <name>FFC</name>
      <classname>FFCWorkbench</classname>
      <subdirectory>./</subdirectory>
      <icon>Resources/icons/FFCWorkbench.svg</icon>
      <freecadmin>0.20.2</freecadmin>
      <pythonmin>3.8</pythonmin>
    </workbench>
  </content>
</package>
