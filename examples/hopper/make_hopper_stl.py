#!/usr/bin/env python3
"""Writes hopper.stl: a pyramidal hopper (funnel) as an ASCII STL, in millimetres.

The hopper is an open shell: a vertical bin section on top of a funnel that narrows to a
square outlet. Frame: z up, the outlet's centre at the origin, the sides parallel to x and y.
Both ends are open. Only the Python 3 standard library is used.

    python3 make_hopper_stl.py                      # the example's hopper.stl
    python3 make_hopper_stl.py --outlet 50 --angle 25 --out my_hopper.stl

soydem reads the triangles as two-sided walls (docs/geometry.md), so the facet normals and
the vertex order do not matter to it; they are written pointing away from the axis all the
same, as CAD programs expect for the outside of a part.
"""

import argparse
import math
import os


def clean(x):
    """x rounded to 1e-9 (no round-off residue such as 20.000000000000004 or 6e-17, and no
    -0), so that the file is the same whatever the platform's math library."""
    return round(x, 9) + 0.0


def polygon(half_width, sides, z):
    """Corners of a regular polygon whose inscribed circle has radius half_width (for four
    sides: a square of side 2 * half_width, edges parallel to x and y)."""
    r = half_width / math.cos(math.pi / sides)
    return [(clean(r * math.cos(2 * math.pi * (k + 0.5) / sides)),
             clean(r * math.sin(2 * math.pi * (k + 0.5) / sides)), clean(z)) for k in range(sides)]


def band(lower, upper):
    """Two triangles per side joining two rings of corners, counter-clockwise seen from
    outside (normal away from the axis)."""
    tris = []
    n = len(lower)
    for k in range(n):
        a, b = lower[k], lower[(k + 1) % n]
        c, d = upper[(k + 1) % n], upper[k]
        tris += [(a, b, c), (a, c, d)]
    return tris


def normal(t):
    (ax, ay, az), (bx, by, bz), (cx, cy, cz) = t
    u, v = (bx - ax, by - ay, bz - az), (cx - ax, cy - ay, cz - az)
    n = (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])
    length = math.sqrt(sum(x * x for x in n))
    return tuple(clean(x / length) for x in n)


def hopper(outlet, top, angle_deg, bin_height, sides):
    """Triangles of the hopper: outlet and top are the widths (mm) across the flats, the
    funnel wall is angle_deg from the vertical."""
    if not (0 < outlet < top):
        raise SystemExit("error: need 0 < --outlet < --top")
    if not (0 < angle_deg < 90):
        raise SystemExit("error: --angle must lie between 0 and 90 degrees (from the vertical)")
    if bin_height < 0 or sides < 3:
        raise SystemExit("error: need --bin-height >= 0 and --sides >= 3")
    funnel_height = (top - outlet) / 2 / math.tan(math.radians(angle_deg))
    rings = [polygon(outlet / 2, sides, 0.0), polygon(top / 2, sides, funnel_height)]
    if bin_height > 0:
        rings.append(polygon(top / 2, sides, funnel_height + bin_height))
    tris = []
    for lower, upper in zip(rings, rings[1:]):
        tris += band(lower, upper)
    return tris, funnel_height


def write_ascii_stl(path, name, tris):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for t in tris:
            f.write("  facet normal {:.9g} {:.9g} {:.9g}\n    outer loop\n".format(*normal(t)))
            for v in t:
                f.write("      vertex {:.9g} {:.9g} {:.9g}\n".format(*v))
            f.write("    endloop\n  endfacet\n")
        f.write(f"endsolid {name}\n")


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--outlet", type=float, default=40.0, help="outlet width across the flats, mm (40)")
    p.add_argument("--top", type=float, default=100.0, help="width of the top of the funnel and the bin, mm (100)")
    p.add_argument("--angle", type=float, default=30.0, help="funnel wall angle from the vertical, degrees (30)")
    p.add_argument("--bin-height", type=float, default=60.0, help="height of the vertical bin section, mm (60; 0: none)")
    p.add_argument("--sides", type=int, default=4, help="sides of the cross-section (4: pyramid; 32: nearly a cone)")
    p.add_argument("--out", default=os.path.join(here, "hopper.stl"), help="output file (hopper.stl here)")
    a = p.parse_args()
    tris, funnel_height = hopper(a.outlet, a.top, a.angle, a.bin_height, a.sides)
    write_ascii_stl(a.out, "hopper", tris)
    print(f"{a.out}: {len(tris)} triangles, outlet {a.outlet:g} mm at z = 0, funnel top {a.top:g} mm "
          f"at z = {funnel_height:.3f} mm, bin top at z = {funnel_height + a.bin_height:.3f} mm")


if __name__ == "__main__":
    main()
