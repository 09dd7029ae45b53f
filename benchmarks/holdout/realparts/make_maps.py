#!/usr/bin/env python
"""Writes the hand-labelled feature maps of real parts (the labels were chosen by hand with
explore.py + renders; see README.md). Re-run to regenerate the JSON files; --render also draws PNGs."""
import json
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
SHARED = Path("/work/shared/realparts")

MAPS = {
    "AS__ANC101.stp": [
        ("boss-1", [70, 83, 85, 71, 84], "boss", "inclined cylindrical boss R38.75 on the sloped face, top edge round, bore R19.4"),
        ("other-1", [23, 52, 53, 54, 22, 24], "other", "arched pad 77.5 x 96 mm standing 10 mm proud of the side wall, R9.3 blends at its foot"),
    ],
    "OCCT__r103ec.stp": [
        ("boss-1", [118, 70, 76, 22], "boss", "tubular boss R12 with through hole R10, torus blend at its foot"),
        ("other-1", [120, 83, 85, 86, 87, 88, 89, 90, 91, 92, 93, 94, 121, 28, 30, 32, 34, 36, 37, 38, 39, 40, 42, 44, 84],
         "other", "raised plateau ~45x65 mm, 5-7 mm high, 15 deg draft, R2 rounded top edge"),
    ],
    "AS__0051_flipping_joystick_assembly.stp": [
        ("boss-1", [140, 141, 217, 142, 152, 153], "boss", "corner screw boss in moulded box, R1.27 pilot hole"),
        ("boss-2", [143, 144, 213, 145, 156, 157], "boss", "corner screw boss in moulded box, R1.27 pilot hole"),
        ("boss-3", [146, 147, 220, 148, 158, 159], "boss", "corner screw boss in moulded box, R1.27 pilot hole"),
        ("boss-4", [149, 150, 215, 151, 154, 155], "boss", "corner screw boss in moulded box, R1.27 pilot hole"),
    ],
    "AS__gehause_rohteil.stp": [
        ("boss-1", [57, 81, 86], "boss", "small boss R3 x 3 mm with hole R2"),
    ],
    "OCCT__ec_soapbox-A.stp": [
        ("rib-1", [71, 72, 73], "rib", "stiffening rib under the moulded soap dish, 2 mm thick, 108 mm long, arched free edge"),
        ("rib-2", [75, 76, 77], "rib", "stiffening rib under the moulded soap dish, 2 mm thick, 108 mm long, arched free edge"),
    ],
    "OCCT__bug29241_nist_ctc_05.stp": [
        ("boss-1", [102, 103, 104, 108, 109, 110, 111], "boss", "tall central boss R31.75 x 190 mm, chamfered top, torus blend at its foot"),
    ],
}


def main():
    render = "--render" in sys.argv
    for part, feats in MAPS.items():
        rel = os.path.relpath(SHARED / part, HERE)
        m = {"format": "ffc-features/1", "part": rel, "units": "mm",
             "features": [{"id": i, "faces": [f"Face{n}" for n in fs], "label": lab, "kind": note} for i, fs, lab, note in feats]}
        out = HERE / (Path(part).stem + ".features.json")
        out.write_text(json.dumps(m, indent=1))
        print(out, rel)
        if render:
            sys.path.insert(0, str(HERE.parent))
            sys.path.insert(0, str(HERE.parents[2]))
            from _geom import render as draw
            from ffc_cad.cad.reader import load_part
            p = load_part(SHARED / part)
            labels = {n: lab for _, fs, lab, _ in feats for n in fs}
            draw(p.faces, labels, HERE / (Path(part).stem + ".png"), part)


main()
