#!/usr/bin/env python3
"""Writes panda_spheres.json, a sphere file (docs/scene-format.md, "Sphere files") for
panda_mobile.urdf: per link, balls whose union contains each of the link's collision primitives.

It trades tightness for fewer spheres against the cover pto generates itself (1 cm beyond
cylinder sides, 3 cm beyond boxes): here up to 2 cm beyond cylinder sides and 5 cm beyond boxes,
and balls that lie inside another ball of their link are dropped. Every centre lies inside its
primitive. Covering arguments:
  - a sphere primitive is its own ball;
  - a cylinder (radius R, length L) is cut into n equal slabs of height h = L / n; the ball about
    a slab's centre of radius sqrt(R^2 + h^2 / 4) holds the slab;
  - a box is bisected along its longest axis until each cell's circumscribed ball (radius the
    half diagonal) reaches at most the tolerance beyond the box's nearest face;
  - centres are rounded to 1e-6 m and radii rounded up with 2e-6 m added, which covers the
    centres' rounding (at most 0.87e-6 m).
Usage: python3 make_panda_spheres.py [urdf] > panda_spheres.json
"""

import json
import math
import sys
import xml.etree.ElementTree as ET

CYLINDER_TOLERANCE = 0.02
BOX_TOLERANCE = 0.05


def rotation(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = (math.cos(r), math.sin(r), math.cos(p), math.sin(p),
                              math.cos(y), math.sin(y))
    # URDF: fixed-axis roll, pitch, yaw: R = Rz(yaw) Ry(pitch) Rx(roll).
    return [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr]]


def place(origin, point):
    xyz, rot = origin
    return [xyz[i] + sum(rot[i][j] * point[j] for j in range(3)) for i in range(3)]


def cylinder(radius, length):
    grow = radius + CYLINDER_TOLERANCE
    h_max = 2.0 * math.sqrt(grow * grow - radius * radius)
    n = max(1, math.ceil(length / h_max - 1e-12))
    h = length / n
    r = math.sqrt(radius * radius + 0.25 * h * h)
    return [([0.0, 0.0, -0.5 * length + (i + 0.5) * h], r) for i in range(n)]


def box(e, centre, half, out):
    r = math.sqrt(sum(x * x for x in half))
    depth = min(e[i] - abs(centre[i]) for i in range(3))
    if r - depth <= BOX_TOLERANCE:
        out.append((centre, r))
        return
    axis = max(range(3), key=lambda i: half[i])
    half = list(half)
    half[axis] *= 0.5
    for sign in (-1.0, 1.0):
        c = list(centre)
        c[axis] += sign * half[axis]
        box(e, c, half, out)


def primitive(geometry):
    shape = geometry[0]
    if shape.tag == "sphere":
        return [([0.0, 0.0, 0.0], float(shape.get("radius")))]
    if shape.tag == "cylinder":
        return cylinder(float(shape.get("radius")), float(shape.get("length")))
    if shape.tag == "box":
        e = [0.5 * float(v) for v in shape.get("size").split()]
        out = []
        box(e, [0.0, 0.0, 0.0], e, out)
        return out
    raise ValueError("unsupported geometry " + shape.tag)


def without_contained(balls):
    kept = []
    for i, (c, r) in enumerate(balls):
        inside = False
        for j, (d, s) in enumerate(balls):
            if i == j:
                continue
            gap = math.dist(c, d) + r
            # Inside another ball (ties: keep the first of equal balls).
            if gap < s - 1e-12 or (abs(gap - s) <= 1e-12 and j < i):
                inside = True
                break
        if not inside:
            kept.append((c, r))
    return kept


def main():
    urdf = sys.argv[1] if len(sys.argv) > 1 else "panda_mobile.urdf"
    links = {}
    for link in ET.parse(urdf).getroot().findall("link"):
        balls = []
        for collision in link.findall("collision"):
            o = collision.find("origin")
            xyz = [float(v) for v in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
            rpy = [float(v) for v in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
            origin = (xyz, rotation(rpy))
            balls += [(place(origin, c), r) for c, r in primitive(collision.find("geometry"))]
        if balls:
            links[link.get("name")] = [
                {"center": [round(x, 6) for x in c], "radius": math.ceil(r * 1e6) / 1e6 + 2e-6}
                for c, r in without_contained(balls)]
    lines = ['{"collision_spheres": {']
    names = list(links)
    for k, name in enumerate(names):
        lines.append('  "%s": [' % name)
        for i, s in enumerate(links[name]):
            c = ", ".join("%.6f" % x for x in s["center"])
            end = "," if i + 1 < len(links[name]) else ""
            lines.append('    {"center": [%s], "radius": %.6f}%s' % (c, s["radius"], end))
        lines.append("  ]" + ("," if k + 1 < len(names) else ""))
    lines.append("}}")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
