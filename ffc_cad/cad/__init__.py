"""CAD adapter: everything that touches the OCP (Open CASCADE) kernel.

read a part and name its faces (:mod:`.reader`), tessellate selected faces densely
(:mod:`.tessellate`), write class labels back as STEP face names and colours (:mod:`.labels`).
"""
