#!/usr/bin/python3
"""Design of the mounting frame's 19-fiducial layout (Resources/Frames/MountingFrame19.frame.json).

Seeded search for a layout that satisfies the constraints documented in Docs/FrameDesign.md:
  * 10 bottom (z = 0) and 9 top (z = GAP) spheres, centres within +-26 mm so that the 4 mm
    spheres stay inside the 60 x 60 mm region;
  * >= 13 mm between centres on one layer (blobs stay apart at every magnification);
  * >= 8 mm in (x, y) between any top and any bottom sphere (no overlap in near-AP views);
  * no symmetry of the square (rotation by 90/180/270 deg, four mirrors) maps the pattern,
    per layer and as a whole, onto itself: every such map leaves some sphere >= 5 mm away
    from any sphere of its layer.
Run it to reproduce the committed layout: it prints the JSON fiducial list.
"""
import json
import math
import random

GAP = 40.0
HALF = 26.0
SYMMETRIES = [
    lambda x, y: (-y, x), lambda x, y: (-x, -y), lambda x, y: (y, -x),
    lambda x, y: (-x, y), lambda x, y: (x, -y), lambda x, y: (y, x), lambda x, y: (-y, -x),
]


def asymmetry(points):
    """Smallest, over the 7 non-identity symmetries, of the largest nearest-neighbour miss."""
    worst = math.inf
    for f in SYMMETRIES:
        miss = max(min(math.dist(f(*p), q) for q in points) for p in points)
        worst = min(worst, miss)
    return worst


def layer(rng, n, others):
    for _ in range(20000):
        pts = []
        for _ in range(n * 200):
            p = (round(rng.uniform(-HALF, HALF), 1), round(rng.uniform(-HALF, HALF), 1))
            if all(math.dist(p, q) >= 13 for q in pts) and all(math.dist(p, q) >= 8 for q in others):
                pts.append(p)
                if len(pts) == n:
                    return pts
    raise RuntimeError("no layout found")


def main():
    rng = random.Random(19)
    while True:
        bottom = layer(rng, 10, [])
        top = layer(rng, 9, bottom)
        if min(asymmetry(bottom), asymmetry(top)) >= 5.0:
            break
    fids = [{"id": i + 1, "layer": "bottom", "center": [x, y, 0.0], "diameter": 4.0} for i, (x, y) in enumerate(bottom)]
    fids += [{"id": i + 11, "layer": "top", "center": [x, y, GAP], "diameter": 4.0} for i, (x, y) in enumerate(top)]
    print("asymmetry bottom %.1f mm, top %.1f mm" % (asymmetry(bottom), asymmetry(top)))
    print(json.dumps(fids))


if __name__ == "__main__":
    main()
