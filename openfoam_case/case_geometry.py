"""The jet bed's wall as a closed STL surface for snappyHexMesh: the half elliptic cylinder
joined with the EB jet ducts, written and checked for closure (every edge shared by two
triangles)."""
from __future__ import annotations

import math
from pathlib import Path

from case_model import Case


def wall_x(case: Case, z: float, side: int) -> float:
    a, b = case.width / 2, case.max_depth
    cx = case.bed_centre_x
    return cx + side * a * math.sqrt(max(0.0, 1 - (z / b) ** 2))


def bed_stl(case: Case) -> tuple[list, int]:
    """Closed triangulated surface of the bed (half elliptic cylinder; flat faces outside the
    domain) joined with the jet ducts (EB). Returns (triangles, number of outline segments)."""
    dx = case.dx
    L = case.length
    a, b = case.width / 2, case.max_depth
    cx = case.bed_centre_x
    # How far the flat faces (front, bottom, top, duct ends) sit outside the domain: 10 dx, well
    # beyond the reach of snapping (tolerance 2 x edge length), or feature snapping on EB
    # meshes pulls points toward the caps' edges (measured: 3 % area defects 3 layers below the top
    # with 2 dx).
    e = 10 * dx
    ylo, yhi = case.origin[1] - e, case.origin[1] + L[1] + e
    zfront = -e
    ducts = case.jets if case.jet_model == "EB" else []

    # Outline parameter t in [0, pi]: x = cx + a cos t, z = b sin t. Chord sag of 1440
    # segments is a * (pi/1440)^2 / 8 ~ 1e-7 m, far below dx.
    N = 1440
    ts = {math.pi * i / N for i in range(N + 1)}
    holes = []                                   # (t0, t1, y0, y1) per duct
    for j in ducts:
        z0, z1 = j.duct_z
        if j.side < 0:
            t0, t1 = math.pi - math.asin(z1 / b), math.pi - math.asin(z0 / b)
        else:
            t0, t1 = math.asin(z0 / b), math.asin(z1 / b)
        # a few extra samples across the hole so the duct/wall intersection is resolved
        for k in range(17):
            ts.add(t0 + (t1 - t0) * k / 16)
        holes.append((t0, t1, j.duct_y[0], j.duct_y[1]))
    ts = sorted(ts)
    # merge near-duplicates
    tt = [ts[0]]
    for t in ts[1:]:
        if t - tt[-1] > 1e-12:
            tt.append(t)
    ts = tt
    ys = sorted({ylo, yhi} | {v for j in ducts for v in j.duct_y})

    tris = []

    def tri(p, q, r, outward):
        n = _cross(_sub(q, p), _sub(r, p))
        if _dot(n, outward) < 0:
            q, r = r, q
        tris.append((p, q, r))

    def quad(p, q, r, s, outward):
        tri(p, q, r, outward)
        tri(p, r, s, outward)

    # Outline points: front-right corner, curve, front-left corner.
    outline = [(cx + a, zfront)] + [(cx + a * math.cos(t), b * math.sin(t)) for t in ts] + [(cx - a, zfront)]
    # Outward normal (in x-z) of each outline segment
    def seg_out(i):
        (x0, z0), (x1, z1) = outline[i], outline[i + 1]
        # outline runs counter-clockwise seen from +y? ensure outward = away from (cx, b/3)
        nx, nz = (z1 - z0), -(x1 - x0)
        xm, zm = (x0 + x1) / 2, (z0 + z1) / 2
        if nx * (xm - cx) + nz * (zm - b / 3) < 0:
            nx, nz = -nx, -nz
        return (nx, 0.0, nz)

    def in_hole(i, y0, y1):
        # segment i of outline between outline[i] and outline[i+1]; curve segments are i=1..len(ts)-1
        if i == 0 or i == len(outline) - 2:
            return False
        tm = (ts[i - 1] + ts[i]) / 2
        ym = (y0 + y1) / 2
        return any(h[0] < tm < h[1] and h[2] < ym < h[3] for h in holes)

    # side walls (curve and the two straight extensions to the front face)
    for i in range(len(outline) - 1):
        (x0, z0), (x1, z1) = outline[i], outline[i + 1]
        out = seg_out(i)
        for k in range(len(ys) - 1):
            y0, y1 = ys[k], ys[k + 1]
            if in_hole(i, y0, y1):
                continue
            quad((x0, y0, z0), (x1, y0, z1), (x1, y1, z1), (x0, y1, z0), out)
    # front face z = zfront, strips in y (conforming with the y breakpoints of the corners)
    for k in range(len(ys) - 1):
        y0, y1 = ys[k], ys[k + 1]
        quad((cx - a, y0, zfront), (cx + a, y0, zfront), (cx + a, y1, zfront), (cx - a, y1, zfront), (0, 0, -1))
    # bottom and top caps: fan from an interior point (the outline is convex)
    c0 = (cx, b / 3)
    for y, out in ((ylo, (0, -1, 0)), (yhi, (0, 1, 0))):
        for i in range(len(outline) - 1):
            (x0, z0), (x1, z1) = outline[i], outline[i + 1]
            tri((c0[0], y, c0[1]), (x0, y, z0), (x1, y, z1), out)
        (x0, z0), (x1, z1) = outline[-1], outline[0]
        tri((c0[0], y, c0[1]), (x0, y, z0), (x1, y, z1), out)
    # ducts
    for j, h in zip(ducts, holes):
        s = j.side
        xout = case.origin[0] - e if s < 0 else case.origin[0] + L[0] + e
        tin = [t for t in ts if h[0] - 1e-12 <= t <= h[1] + 1e-12]
        cz = sorted((b * math.sin(t), cx + a * math.cos(t)) for t in tin)   # (z, x_wall) along the hole edge
        yk = [y for y in ys if j.duct_y[0] - 1e-12 <= y <= j.duct_y[1] + 1e-12]
        # faces y = y0 (outward -y) and y = y1 (+y): strips between the wall curve and x = xout
        for y, out in ((j.duct_y[0], (0, -1, 0)), (j.duct_y[1], (0, 1, 0))):
            for (za, xa), (zb, xb) in zip(cz[:-1], cz[1:]):
                quad((xout, y, za), (xa, y, za), (xb, y, zb), (xout, y, zb), out)
        # faces z = z0 (outward -z) and z = z1 (+z)
        for (z, xw), out in ((cz[0], (0, 0, -1)), (cz[-1], (0, 0, 1))):
            for ya, yb in zip(yk[:-1], yk[1:]):
                quad((xout, ya, z), (xw, ya, z), (xw, yb, z), (xout, yb, z), out)
        # far-end cap x = xout (outside the domain)
        for (za, _), (zb, _) in zip(cz[:-1], cz[1:]):
            for ya, yb in zip(yk[:-1], yk[1:]):
                quad((xout, ya, za), (xout, ya, zb), (xout, yb, zb), (xout, yb, za), (s, 0, 0))
    return tris, len(outline) - 1


def _sub(p, q):
    return (p[0] - q[0], p[1] - q[1], p[2] - q[2])


def _cross(u, v):
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def write_stl(path: Path, name: str, tris):
    with open(path, "w") as f:
        f.write(f"solid {name}\n")
        for p, q, r in tris:
            n = _cross(_sub(q, p), _sub(r, p))
            m = math.sqrt(_dot(n, n)) or 1.0
            f.write(f" facet normal {n[0]/m:.9e} {n[1]/m:.9e} {n[2]/m:.9e}\n  outer loop\n")
            for v in (p, q, r):
                f.write(f"   vertex {v[0]:.12e} {v[1]:.12e} {v[2]:.12e}\n")
            f.write("  endloop\n endfacet\n")
        f.write(f"endsolid {name}\n")


def check_closed(tris) -> int:
    """Number of edges not shared by exactly two triangles (0 for a closed surface)."""
    from collections import Counter
    key = lambda v: (round(v[0], 10), round(v[1], 10), round(v[2], 10))
    c = Counter()
    for t in tris:
        ks = [key(v) for v in t]
        for i in range(3):
            c[tuple(sorted((ks[i], ks[(i + 1) % 3])))] += 1
    return sum(1 for v in c.values() if v != 2)
