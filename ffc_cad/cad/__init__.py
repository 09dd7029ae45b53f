"""CAD adapter: everything that touches the OCP (Open CASCADE) kernel.

read a part and name its faces (:mod:`.reader`), tessellate selected faces densely
(:mod:`.tessellate`), write class labels back as STEP face names and colours (:mod:`.labels`).
OCP 7.9 (cadquery 2.8) and 8.0 (build123d 0.13) both work; :mod:`.occt` holds the names that differ.
"""

from ffc_cad.extras import Extra, require

require("OCP", Extra.BUILD123D, "reading CAD parts")
