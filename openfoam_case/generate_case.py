#!/usr/bin/env python3
"""Generate an OpenFOAM case for our fluid solver from a scene file (TOML).

    python3 openfoam_case/generate_case.py SCENE.toml|CASE.json CASE_DIR [--dx DX] [--jets EB|flow|none] [--np N] [--coupled NAME]
        [--fixed-dt DT | --initial-dt DT] [--monitor-every N | --monitor-time T] [--probes FILE] [--max-steps K]
        [--control-only]

No case is edited by hand: everything under CASE_DIR is written here from the scene.
Two geometries (``[fluid.geometry] kind``):

* ``box``: a rectangular column, blockMesh only. Inlet at y = 0 (uniform superficial
  velocity), pressure outlet at y = Ly, side walls slip or no-slip. For settling,
  packed-bed and fluidized-bed checks.
* ``jet_bed``: the semicircular bed of the paper. The blockMesh background grid *is* the
  coupling grid (origin, dx, counts). The bed wall, an elliptic cylinder with semi-axes
  W/2 along x and D_mx along z, centred at x = Lx/2 on the front plane z = 0, extruded
  along y, is written as an STL and cut into the grid with snappyHexMesh. The front plane
  z = 0 is the domain boundary itself; the STL's flat faces (front, bottom, top) lie
  outside the domain so that only the curved wall (and the jet ducts) cross the mesh
  (docs/design.md, "External tools"). Jet models:
    - ``EB``: square ducts joined with the bed into one closed surface, walls on grid planes,
      extended to the domain sides; the inflow patch is a window of n x n faces at the
      duct's far end (on the domain side), n = round(sqrt(pi/4) D_j / dx), centred on the
      jet axis. At the paper's dx = 1.71 mm, n = 2: area 4 dx^2 = pi D_j^2 / 4 inside a
      3 dx duct, as in the paper (sec. 3.3: "square ducts with an edge length of 3dx ...
      enclose four uncut cells").
    - ``flow``: no ducts; topoSet selects the n x n bed-wall faces at the jet position
      whose normal is within 45 deg of x, createPatch makes them an inflow patch.
  Both impose the jet's volumetric flow U_j pi D_j^2 / 4 (flowRateInletVelocity), not a
  velocity, because whole faces are selected and the patch area comes in steps.

Monitors (function objects, whitespace-separated .dat files under postProcessing/, turned
into CSV by openfoam_case/monitors_to_csv.py): ``pressureTap`` (volume average of p over a
small box of cells at the back wall at y_DP), ``inletPressure`` (area average of p over
the inlet plane; its logged/written area is the bed cross-section), ``outletPressure``.

The scene is not read here: `jetbed scene resolve SCENE` (the scene crate, the one reader of
scene files) checks it and writes the resolved case, JSON with every default filled in and
every derived value computed (jet layout, tap elevation, inlet table); this script reads that,
given a .json, or runs it for a .toml ($JETBED or target/release/jetbed). The keys are
documented in docs/openfoam.md; a bad value stops with a message naming the key and the
allowed range.
"""
from __future__ import annotations

import argparse
import re
import json
import math
import os
import shutil
import sys
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent


class SceneError(Exception):
    """A bad scene (as `jetbed scene resolve` reports it, naming the key) or a bad option."""


# --------------------------------------------------------------------------- the resolved case

@dataclass
class Jet:
    name: str          # jetLeft / jetRight
    side: int          # -1: left wall (duct to x = 0), +1: right wall (duct to x = Lx)
    elevation: float   # nominal y of the axis (m)
    depth: float       # nominal z of the axis (m)
    # filled by layout():
    window_y: tuple = (0.0, 0.0)
    window_z: tuple = (0.0, 0.0)
    duct_y: tuple = (0.0, 0.0)
    duct_z: tuple = (0.0, 0.0)
    axis: tuple = (0.0, 0.0)


@dataclass
class Case:
    kind: str
    origin: list
    dx: float
    cells: list
    rho: float
    mu: float
    inlet_velocity: float
    gravity: list
    end_time: float
    dt: float
    max_co: float
    write_interval: float
    side_walls: str = "noSlip"
    y_ends: str = "inflow_outlet"      # box: "inflow_outlet" or "periodic" (cyclic inlet/outlet pair)
    width: float = 0.0
    max_depth: float = 0.0
    jet_model: str = "none"
    jet_diameter: float = 0.0
    jet_velocity: float = 0.0
    duct_edge: float = 0.0
    jets: list = field(default_factory=list)
    window_cells: int = 0
    duct_cells: int = 0
    tap_elevation: float | None = None
    eps_g: float = 1.0
    beta: float = 0.0
    u_p: list = field(default_factory=lambda: [0.0, 0.0, 0.0])
    n_procs: int = 1
    n_outer: int = 1
    n_corr: int = 2
    eps_rate: float = 0.0
    voidage_rate: bool = True
    inlet_ramp: list = field(default_factory=list)
    taylor_green: tuple | None = None   # (amplitude m/s, wavelength m) of [fluid.taylor_green]
    bed_centre_x: float = 0.0           # x of the bed's ellipse centre (m)
    checkpoint_every: int = 100         # fluid steps between a coupled run's checkpoints

    @property
    def length(self):
        return [self.cells[i] * self.dx for i in range(3)]


def jetbed_binary() -> Path:
    """The `jetbed` program that resolves scenes: $JETBED, or the release build of this repository."""
    p = Path(os.environ.get("JETBED") or HERE.parent / "target" / "release" / "jetbed")
    if not p.exists():
        raise SceneError(f"{p} not found: build it with `cargo build --release --bin jetbed` (or set JETBED)")
    return p


def resolve_scene(path: Path, dx=None, jets=None, np_=None) -> dict:
    """`jetbed scene resolve SCENE`: the scene's gas with every default filled in and every
    derived value computed (jet layout, tap, inlet table); the scene is checked there."""
    cmd = [str(jetbed_binary()), "scene", "resolve", str(path)]
    for flag, v in (("--dx", dx), ("--jets", jets), ("--np", np_)):
        if v is not None:
            cmd += [flag, str(v)]
    env = dict(os.environ, RUST_BACKTRACE="0", RUST_LIB_BACKTRACE="0")
    r = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if r.returncode != 0:
        raise SceneError(r.stderr.strip().removeprefix("Error: "))
    return json.loads(r.stdout)


def read_case(path: Path, dx=None, jets=None, np_=None) -> tuple[Case, dict]:
    """The case of a resolved case (JSON, from `jetbed scene resolve`) or of a scene (TOML,
    resolved here through `jetbed`). Nothing is checked or derived here."""
    if path.suffix == ".json":
        if (dx, jets, np_) != (None, None, None):
            raise SceneError("--dx, --jets and --np apply to a scene: give them to `jetbed scene resolve`")
        r = json.loads(path.read_text())
    else:
        r = resolve_scene(path, dx, jets, np_)
    keys = {f for f in Case.__dataclass_fields__}
    case = Case(**{k: v for k, v in r.items() if k in keys and k != "jets"})
    case.inlet_ramp = [tuple(p) for p in r["inlet_ramp"]]
    case.taylor_green = tuple(r["taylor_green"]) if r["taylor_green"] is not None else None
    case.jets = [Jet(j["name"], j["side"], j["elevation"], j["depth"], tuple(j["window_y"]), tuple(j["window_z"]),
                     tuple(j["duct_y"]), tuple(j["duct_z"]), tuple(j["axis"])) for j in r["jets"]]
    return case, r


def taylor_green_cells(case: Case) -> list:
    """The initial velocity of every cell (blockMesh order: x fastest, then y, then z), as
    fluid/src/initial.rs sets it: u_x = A sin(k x) cos(k z), u_z = -A cos(k x) sin(k z) about
    the grid origin, k = 2 pi / wavelength, u_y the interstitial inflow velocity."""
    a, lam = case.taylor_green
    k = 2 * math.pi / lam
    nx, ny, nz = case.cells
    uy = case.inlet_velocity / case.eps_g
    out = []
    for kk in range(nz):
        z = (kk + 0.5) * case.dx
        for _ in range(ny):
            for i in range(nx):
                x = (i + 0.5) * case.dx
                out.append((a * math.sin(k * x) * math.cos(k * z), uy, -a * math.cos(k * x) * math.sin(k * z)))
    return out


# --------------------------------------------------------------------------- geometry (STL)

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


# --------------------------------------------------------------------------- dictionaries

HEADER = """/*--------------------------------*- C++ -*----------------------------------*\\
  Generated by openfoam_case/generate_case.py from {scene}. Do not edit: regenerate.
\\*---------------------------------------------------------------------------*/
FoamFile
{{
    version     2.0;
    format      ascii;
    class       {cls};
    {loc}object      {obj};
}}
"""


def foam_file(path: Path, cls: str, obj: str, body: str, scene: str, location: str | None = None):
    path.parent.mkdir(parents=True, exist_ok=True)
    loc = f'location    "{location}";\n    ' if location else ""
    path.write_text(HEADER.format(scene=scene, cls=cls, obj=obj, loc=loc) + body)


def v3(v):
    return f"({v[0]:.12g} {v[1]:.12g} {v[2]:.12g})"


def block_mesh_dict(case: Case) -> str:
    o, n, L = case.origin, case.cells, case.length
    x0, y0, z0 = o
    x1, y1, z1 = o[0] + L[0], o[1] + L[1], o[2] + L[2]
    if case.kind == "box":
        side = "wall"
        if case.y_ends == "periodic":
            # the column's ends joined: a translational cyclic pair (the same faces, 1 Ly apart)
            ends = """    inlet  { type cyclic; neighbourPatch outlet; faces ((1 5 4 0)); }
    outlet { type cyclic; neighbourPatch inlet; faces ((3 7 6 2)); }
"""
        else:
            ends = """    inlet  { type patch; faces ((1 5 4 0)); }
    outlet { type patch; faces ((3 7 6 2)); }
"""
        patches = ends + f"""
    walls  {{ type {side}; faces ((0 4 7 3) (2 6 5 1) (0 3 2 1) (4 5 6 7)); }}
"""
    else:
        patches = """    inlet  { type patch; faces ((1 5 4 0)); }
    outlet { type patch; faces ((3 7 6 2)); }
    front  { type wall;  faces ((0 3 2 1)); }
    sideLeft  { type wall; faces ((0 4 7 3)); }
    sideRight { type wall; faces ((2 6 5 1)); }
    back   { type wall;  faces ((4 5 6 7)); }
"""
    return f"""
// Background grid = the coupling grid: origin {v3(o)}, dx {case.dx:.12g}, cells {n[0]} {n[1]} {n[2]}.
scale 1;
vertices
(
    ({x0:.12g} {y0:.12g} {z0:.12g}) ({x1:.12g} {y0:.12g} {z0:.12g}) ({x1:.12g} {y1:.12g} {z0:.12g}) ({x0:.12g} {y1:.12g} {z0:.12g})
    ({x0:.12g} {y0:.12g} {z1:.12g}) ({x1:.12g} {y0:.12g} {z1:.12g}) ({x1:.12g} {y1:.12g} {z1:.12g}) ({x0:.12g} {y1:.12g} {z1:.12g})
);
blocks ( hex (0 1 2 3 4 5 6 7) ({n[0]} {n[1]} {n[2]}) simpleGrading (1 1 1) );
edges ();
boundary
(
{patches});
mergePatchPairs ();
"""


def snappy_dict(case: Case) -> str:
    L = case.length
    cx = case.bed_centre_x
    # a point inside the bed, away from every face: centre x, a bit above mid-height, mid-depth
    # (offset by irrational fractions of dx so it is never on a face)
    loc = (cx + 0.31 * case.dx, case.origin[1] + L[1] * 0.5 + 0.37 * case.dx, case.max_depth * 0.5 + 0.23 * case.dx)
    eb = case.jet_model == "EB"
    features = '        { file "bed.eMesh"; level 0; }\n' if eb else ""
    total = case.cells[0] * case.cells[1] * case.cells[2]
    return f"""
// Settings measured to work on this bed (docs/design.md, "External tools"): level (0 0), no layers,
// nSmoothPatch 3, tolerance 2, nRelaxIter 5, mergePatchFaces false, nSolveIter 0.
castellatedMesh true;
snap            true;
addLayers       false;
mergePatchFaces false;

geometry
{{
    bed.stl {{ type triSurfaceMesh; name bed; }}
}}

castellatedMeshControls
{{
    maxLocalCells   {max(total, 1000000)};
    maxGlobalCells  {max(2 * total, 2000000)};
    minRefinementCells 0;
    maxLoadUnbalance 0.10;
    nCellsBetweenLevels 1;
    features
    (
{features}    );
    refinementSurfaces
    {{
        bed {{ level (0 0); patchInfo {{ type wall; }} }}
    }}
    resolveFeatureAngle 30;
    refinementRegions {{}}
    locationInMesh {v3(loc)};
    allowFreeStandingZoneFaces false;
}}

snapControls
{{
    nSmoothPatch    3;
    tolerance       2.0;
    nSolveIter      0;
    nRelaxIter      5;
    nFeatureSnapIter {10 if eb else 0};
    implicitFeatureSnap false;
    explicitFeatureSnap {"true" if eb else "false"};
    multiRegionFeatureSnap false;
}}

addLayersControls
{{
    relativeSizes true;
    layers {{}}
    expansionRatio 1.0;
    finalLayerThickness 0.3;
    minThickness 0.1;
    nGrow 0;
    featureAngle 60;
    nRelaxIter 3;
    nSmoothSurfaceNormals 1;
    nSmoothNormals 3;
    nSmoothThickness 10;
    maxFaceThicknessRatio 0.5;
    maxThicknessToMedialRatio 0.3;
    minMedialAxisAngle 90;
    nBufferCellsNoExtrude 0;
    nLayerIter 50;
}}

meshQualityControls
{{
    maxNonOrtho 65;
    maxBoundarySkewness 20;
    maxInternalSkewness 4;
    maxConcave 80;
    minVol 1e-13;
    minTetQuality 1e-15;
    minArea -1;
    minTwist 0.02;
    minDeterminant 0.001;
    minFaceWeight 0.05;
    minVolRatio 0.01;
    minTriangleTwist -1;
    nSmoothScale 4;
    errorReduction 0.75;
    relaxed {{ maxNonOrtho 75; }}
}}

writeFlags ();
mergeTolerance 1e-6;
"""


def feature_dict(case: Case) -> str:
    return """
bed.stl
{
    extractionMethod    extractFromSurface;
    extractFromSurfaceCoeffs { includedAngle 150; }
    subsetFeatures { nonManifoldEdges no; openEdges yes; }
    writeObj            no;
}
"""


def topo_set_dict(case: Case) -> str:
    dx = case.dx
    acts = []
    L = case.length
    if case.kind == "jet_bed":
        cx = case.bed_centre_x
        b = case.max_depth
        # Pressure tap: the paper's ~18-cell volume at the back wall (3 x 3 cells of 1.71 mm
        # across, 2 deep, half of them cut): a box 5.13 mm x 5.13 mm x 3.42 mm, never smaller
        # than one cell of the grid in use.
        h = max(1.5 * 0.00171, 0.75 * dx)
        dz = max(2 * 0.00171, 1.5 * dx)
        y = case.tap_elevation
        acts.append(f"""    {{ name pressureTapSet; type cellSet; action new; source boxToCell;
      box ({cx - h:.12g} {y - h:.12g} {b - dz:.12g}) ({cx + h:.12g} {y + h:.12g} {b + dx:.12g}); }}
    {{ name pressureTap; type cellZoneSet; action new; source setToCellZone; set pressureTapSet; }}""")
        for j in case.jets:
            (wy0, wy1), (wz0, wz1) = j.window_y, j.window_z
            eps = 0.25 * dx   # window edges lie on grid lines; face centres are dx/2 away from them
            if case.jet_model == "EB":
                xb = case.origin[0] if j.side < 0 else case.origin[0] + L[0]
                patch = "sideLeft" if j.side < 0 else "sideRight"
                acts.append(f"""    {{ name {j.name}Set; type faceSet; action new; source patchToFace; patch {patch}; }}
    {{ name {j.name}Set; type faceSet; action subset; source boxToFace;
      box ({xb - eps:.12g} {wy0 + eps:.12g} {wz0 + eps:.12g}) ({xb + eps:.12g} {wy1 - eps:.12g} {wz1 - eps:.12g}); }}""")
            else:
                xw = wall_x(case, 0.5 * (wz0 + wz1), j.side)
                acts.append(f"""    {{ name {j.name}Set; type faceSet; action new; source patchToFace; patch bed; }}
    {{ name {j.name}Set; type faceSet; action subset; source boxToFace;
      box ({xw - 2 * dx:.12g} {wy0 + eps:.12g} {wz0 + eps:.12g}) ({xw + 2 * dx:.12g} {wy1 - eps:.12g} {wz1 - eps:.12g}); }}
    {{ name {j.name}Set; type faceSet; action subset; source normalToFace; normal ({j.side} 0 0); cos 0.3; }}""")
    body = "\nactions\n(\n" + "\n".join(acts) + "\n);\n"
    return body


def create_patch_dict(case: Case) -> str:
    pats = []
    for j in case.jets:
        pats.append(f"    {{ name {j.name}; patchInfo {{ type patch; }} constructFrom set; set {j.name}Set; }}")
    return "\npointSync false;\npatches\n(\n" + "\n".join(pats) + "\n);\n"


def control_dict(case: Case, solver: str, checkpoint_every: int = 0, fixed_dt: float | None = None,
                 monitor_every: int = 1, probes: list | None = None,
                 initial_dt: float | None = None, monitor_time: float | None = None) -> str:
    """system/controlDict. `fixed_dt` (s): constant step instead of the Courant-limited one;
    `initial_dt` (s): the Courant-limited step's first step (default the scene's dt, which is
    also its largest step); `monitor_every`: the monitors are evaluated and written every this
    many steps, or every `monitor_time` (s) of simulated time where given; `probes`: points (m)
    where U is sampled (a `jetProbes` function object, same interval)."""
    fos = []
    if case.kind == "jet_bed":
        fos.append("""    pressureTap
    {
        type            volFieldValue;
        libs            (fieldFunctionObjects);
        regionType      cellZone;
        name            pressureTap;
        operation       volAverage;
        fields          (p);
        writeFields     false;
        writeControl    timeStep;
        writeInterval   MONITOR_EVERY;
        log             true;
    }""".replace("MONITOR_EVERY", str(monitor_every)))
    fos.append("""    inletPressure
    {
        type            surfaceFieldValue;
        libs            (fieldFunctionObjects);
        regionType      patch;
        name            inlet;
        operation       areaAverage;
        fields          (p);
        writeFields     false;
        writeArea       true;
        surfaceFormat   none;
        writeControl    timeStep;
        writeInterval   MONITOR_EVERY;
        log             true;
    }
    outletPressure
    {
        type            surfaceFieldValue;
        libs            (fieldFunctionObjects);
        regionType      patch;
        name            outlet;
        operation       areaAverage;
        fields          (p);
        writeFields     false;
        writeArea       true;
        surfaceFormat   none;
        writeControl    timeStep;
        writeInterval   MONITOR_EVERY;
        log             true;
    }""".replace("MONITOR_EVERY", str(monitor_every)))
    for pname in ["inlet", "outlet"] + [j.name for j in case.jets]:
        fos.append(f"""    {pname}Flow
    {{
        type            surfaceFieldValue;
        libs            (fieldFunctionObjects);
        regionType      patch;
        name            {pname};
        operation       sum;
        fields          (phi);
        writeFields     false;
        surfaceFormat   none;
        writeControl    timeStep;
        writeInterval   {monitor_every};
        log             true;
    }}""")
    if probes:
        pts = "".join(f"            ({x:.9e} {y:.9e} {z:.9e})\n" for x, y, z in probes)
        fos.append(f"""    jetProbes
    {{
        type            probes;
        libs            (sampling);
        fields          (U);
        writeControl    timeStep;
        writeInterval   {monitor_every};
        probeLocations
        (
{pts}        );
    }}""")
    dt = case.dt if fixed_dt is None else fixed_dt
    first_dt = dt if initial_dt is None else initial_dt
    if monitor_time is not None:
        fos = [f.replace(f"writeControl    timeStep;\n        writeInterval   {monitor_every};",
                         f"writeControl    adjustableRunTime;\n        writeInterval   {monitor_time:.12g};")
               for f in fos]
    return f"""
application     {solver};
startFrom       latestTime;
startTime       0;
stopAt          endTime;
endTime         {case.end_time:.12g};
deltaT          {first_dt:.12g};
writeControl    {"runTime" if checkpoint_every else "adjustableRunTime"};
writeInterval   {case.write_interval:.12g};
purgeWrite      0;
writeFormat     binary;
writePrecision  12;
writeCompression off;
timeFormat      general;
timePrecision   10;
runTimeModifiable false;
adjustTimeStep  {"no" if fixed_dt is not None else "yes"};
maxCo           {case.max_co:.12g};
maxDeltaT       {dt:.12g};
// jetbedFoam, coupled: a restart time folder (with uniform/couplingStep) every this many
// fluid steps, at the DEM side's checkpoint steps ([coupling] checkpoint_every); 0 = off.
// Coupled cases write with `runTime` (the step nearest each write time), not
// adjustableRunTime: that one shortens steps to land on write times counted from the start
// time, so a restarted run would take other steps than the uninterrupted one.
checkpointEvery {checkpoint_every};

functions
{{
{chr(10).join(fos)}
}}
"""


def fv_schemes() -> str:
    return """
ddtSchemes      { default Euler; }
gradSchemes     { default Gauss linear; }
divSchemes
{
    default         none;
    div(phi,U)      Gauss limitedLinearV 1;
    div((nuEff*dev2(T(grad(U)))))  Gauss linear;
    div(((eps_g*nu)*dev2(T(grad(U))))) Gauss linear;
}
laplacianSchemes { default Gauss linear limited corrected 0.5; }
interpolationSchemes { default linear; }
snGradSchemes   { default limited corrected 0.5; }
"""


def fv_solution(case: Case) -> str:
    return f"""
solvers
{{
    p
    {{
        solver          GAMG;
        smoother        GaussSeidel;
        tolerance       1e-8;
        relTol          0.01;
    }}
    pFinal
    {{
        $p;
        relTol          0;
    }}
    "(U|UFinal)"
    {{
        solver          smoothSolver;
        smoother        symGaussSeidel;
        tolerance       1e-9;
        relTol          0;
    }}
}}

PIMPLE
{{
    nOuterCorrectors {case.n_outer};
    nCorrectors      {case.n_corr};
    nNonOrthogonalCorrectors 1;
    pRefCell        0;
    pRefValue       0;
}}

relaxationFactors
{{
    equations {{ ".*" 1; }}
}}
"""


def decompose_dict(case: Case) -> str:
    n = case.n_procs
    # split along y (the long axis): equal slabs keep the cut-cell load roughly balanced
    return f"""
numberOfSubdomains {n};
method          simple;
coeffs          {{ n (1 {n} 1); }}
"""


def fields(case: Case, scene: str, root: Path):
    """Initial fields in 0.orig/ (copied to 0/ after meshing; createPatch and snappy leave 0.orig alone)."""
    walls_u = "slip" if (case.kind == "box" and case.side_walls == "slip") else "noSlip"
    z = root / "0.orig"
    Us = case.inlet_velocity
    jets_u = "".join(f"""    {j.name}
    {{
        type            flowRateInletVelocity;
        volumetricFlowRate constant {case.jet_velocity * math.pi * case.jet_diameter ** 2 / 4:.12g};
        extrapolateProfile false;
        value           uniform (0 0 0);
    }}
""" for j in case.jets)
    jets_zg = "".join(f"    {j.name} {{ type zeroGradient; }}\n" for j in case.jets)
    wall_u = f"""    "(walls|front|back|sideLeft|sideRight|bed)"
    {{
        type            {walls_u};
    }}
"""
    # Inflow: uniform superficial velocity U_s at y = 0. The solver's U is the interstitial gas
    # velocity, so its inlet value is U_s / eps_g(inlet face); the solver sets it every step
    # from `superficialVelocity` (see openfoam_case/solver/jetbedFoam/README in docs/openfoam.md).
    if case.taylor_green is None:
        internal = f"uniform (0 {Us / case.eps_g:.12g} 0)"
    else:
        cells = taylor_green_cells(case)
        rows = "\n".join(f"({u:.17g} {v:.17g} {w:.17g})" for u, v, w in cells)
        internal = f"nonuniform List<vector>\n{len(cells)}\n(\n{rows}\n)\n"
    periodic = case.kind == "box" and case.y_ends == "periodic"
    cyclic = "    inlet  { type cyclic; }\n    outlet { type cyclic; }\n"
    ends_u = cyclic if periodic else f"""    inlet
    {{
        type            fixedValue;
        value           uniform (0 {Us / case.eps_g:.12g} 0);
    }}
    outlet
    {{
        type            pressureInletOutletVelocity;
        value           uniform (0 0 0);
    }}
"""
    ends_p = cyclic if periodic else """    inlet           { type fixedFluxPressure; value uniform 0; }
    outlet          { type fixedValue; value uniform 0; }
"""
    foam_file(z / "U", "volVectorField", "U", f"""
dimensions      [0 1 -1 0 0 0 0];
internalField   {internal};
boundaryField
{{
{ends_u}{wall_u}{jets_u}}}
""", scene, "0")
    foam_file(z / "p", "volScalarField", "p", f"""
// Pressure in Pa (not kinematic): the momentum equation is divided by rho_g in the solver.
dimensions      [1 -1 -2 0 0 0 0];
internalField   uniform 0;
boundaryField
{{
{ends_p}    "(walls|front|back|sideLeft|sideRight|bed)" {{ type fixedFluxPressure; value uniform 0; }}
{"".join(f"    {j.name} {{ type fixedFluxPressure; value uniform 0; }}" + chr(10) for j in case.jets)}}}
""", scene, "0")
    for name, cls, dim, val in (("eps_g", "volScalarField", "[0 0 0 0 0 0 0]", f"{case.eps_g:.12g}"),
                                ("beta", "volScalarField", "[1 -3 -1 0 0 0 0]", f"{case.beta:.12g}"),
                                ("beta_up", "volVectorField", "[1 -2 -2 0 0 0 0]", v3([case.beta * u for u in case.u_p]))):
        foam_file(z / name, cls, name, f"""
// Filled by the coupling every fluid step; this is the value before the first exchange.
dimensions      {dim};
internalField   uniform {val};
boundaryField
{{
    ".*" {{ type zeroGradient; }}
{cyclic if periodic else ""}}}
""", scene, "0")


def allrun(case: Case, solver: str, run: str) -> str:
    """Allrun of a coupled case: (decomposePar,) the solver, monitors to CSV. Started through
    scripts/openfoam_run.sh after scripts/openfoam_mesh.sh. The solver's pid goes to
    solver.pid; TERM/INT are forwarded to it so stopping Allrun stops the solver.
    `Allrun --resume TIME` restarts from time folder TIME of an interrupted run (controlDict
    startFrom startTime; no decomposePar: processor*/TIME is used as it is)."""
    root = Path(__file__).resolve().parent.parent
    run_sh = root / "scripts" / "openfoam_run.sh"
    conv = root / "openfoam_case" / "monitors_to_csv.py"
    n = case.n_procs
    if n > 1:
        start = f"""if [ -z "$RESUME" ]; then
sed -i -E "s/^numberOfSubdomains .*/numberOfSubdomains {n};/; s/^coeffs .*/coeffs          {{ n (1 {n} 1); }}/" system/decomposeParDict
"{run_sh}" decomposePar -force -case . > log.decomposePar 2>&1 || {{ echo "Allrun: decomposePar failed (log.decomposePar)" >&2; tail -n 20 log.decomposePar >&2; exit 1; }}
else
    for d in processor*; do [ -d "$d/$RESUME" ] || {{ echo "Allrun: --resume $RESUME: $d/$RESUME does not exist" >&2; exit 2; }}; done
fi
"{run_sh}" mpirun -np {n} {solver} -parallel -case . &"""
        post = f'"{run_sh}" reconstructPar -case . > log.reconstructPar 2>&1 || echo "Allrun: reconstructPar failed (log.reconstructPar)" >&2'
    else:
        start = f'"{run_sh}" {solver} -case . &'
        post = ":"
    return f"""#!/usr/bin/env bash
# Generated by openfoam_case/generate_case.py --coupled {run}: the fluid side of coupled run
# {run} ({n} process(es)). Mesh first (scripts/openfoam_mesh.sh CASE), then start this and the
# DEM side (scripts/run_coupled.sh does both).
set -uo pipefail
cd "$(dirname "${{BASH_SOURCE[0]}}")"
[ -f constant/polyMesh/faces ] || {{ echo "Allrun: no mesh in $PWD; run scripts/openfoam_mesh.sh first" >&2; exit 2; }}
RESUME=""
if [ "${{1:-}}" = "--resume" ]; then
    RESUME="${{2:?Allrun --resume TIME}}"
    sed -i -E "s/^startFrom .*/startFrom       startTime;/; s/^startTime .*/startTime       $RESUME;/" system/controlDict
    [ -d "$RESUME" ] || [ -d "processor0/$RESUME" ] || {{ echo "Allrun: --resume $RESUME: no time folder $RESUME" >&2; exit 2; }}
    echo "Allrun: restarting from time $RESUME"
else
    sed -i -E "s/^startFrom .*/startFrom       latestTime;/; s/^startTime .*/startTime       0;/" system/controlDict
    [ -d 0 ] || cp -r 0.orig 0
fi
{start}
pid=$!
echo $pid > solver.pid
trap 'kill -TERM $pid 2>/dev/null' TERM INT
rc=0
while :; do
    wait $pid; rc=$?
    kill -0 $pid 2>/dev/null || break
done
{post}
python3 "{conv}" . > log.monitors_to_csv 2>&1 || echo "Allrun: monitors_to_csv failed (log.monitors_to_csv)" >&2
if [ $rc -ne 0 ]; then echo "Allrun: {solver} exited with status $rc" >&2; fi
exit $rc
"""


def inlet_function(case: Case) -> str:
    """The inlet's U_s(t) as an OpenFOAM Function1 of vectors: constant, or a clamped linear table."""
    if not case.inlet_ramp:
        return f"(0 {case.inlet_velocity:.12g} 0)"
    rows = " ".join(f"({t:.12g} (0 {v:.12g} 0))" for t, v in case.inlet_ramp)
    return f"table ({rows})"


def read_probes(path: Path) -> list:
    """Probe points from a file of `x y z` lines (m); blank lines and `#` comments skipped."""
    pts = []
    try:
        text = path.read_text()
    except OSError as e:
        raise SceneError(f"--probes {path}: {e}")
    for n, line in enumerate(text.splitlines(), 1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        try:
            xyz = [float(v) for v in line.split()]
        except ValueError:
            xyz = []
        if len(xyz) != 3 or not all(math.isfinite(v) for v in xyz):
            raise SceneError(f"--probes {path}: line {n} is not three numbers `x y z` (m): {line!r}")
        pts.append(tuple(xyz))
    if not pts:
        raise SceneError(f"--probes {path}: no points")
    return pts


def write_case(case: Case, scene_path: Path, out: Path, solver: str, coupled: str | None = None,
               fixed_dt: float | None = None, monitor_every: int = 1, probes: list | None = None,
               max_steps: int = 0, initial_dt: float | None = None, monitor_time: float | None = None):
    scene = scene_path.name
    if out.exists():
        # only ever remove what this script made
        if not (out / "case.json").exists():
            raise SceneError(f"{out} exists and was not made by generate_case.py (no case.json); refusing to overwrite")
        shutil.rmtree(out)
    (out / "system").mkdir(parents=True)
    (out / "constant" / "triSurface").mkdir(parents=True)
    foam_file(out / "system" / "blockMeshDict", "dictionary", "blockMeshDict", block_mesh_dict(case), scene, "system")
    cp_every = case.checkpoint_every if coupled is not None else 0
    foam_file(out / "system" / "controlDict", "dictionary", "controlDict", control_dict(case, solver, cp_every, fixed_dt, monitor_every, probes,
                                                                                      initial_dt, monitor_time), scene, "system")
    foam_file(out / "system" / "fvSchemes", "dictionary", "fvSchemes", fv_schemes(), scene, "system")
    foam_file(out / "system" / "fvSolution", "dictionary", "fvSolution", fv_solution(case), scene, "system")
    n = case.cells
    foam_file(out / "system" / "couplingGrid", "dictionary", "couplingGrid", f"""
// The coupling grid both sides agree on (docs/design.md, "Two processes, one grid"); the blockMesh background grid.
origin  {v3(case.origin)};
dx      {case.dx:.12g};
cells   ({n[0]} {n[1]} {n[2]});
""", scene, "system")
    foam_file(out / "system" / "decomposeParDict", "dictionary", "decomposeParDict", decompose_dict(case), scene, "system")
    nu = case.mu / case.rho
    foam_file(out / "constant" / "transportProperties", "dictionary", "transportProperties", f"""
transportModel  Newtonian;
rho             {case.rho:.12g};   // kg/m^3
nu              {nu:.12g};   // m^2/s (= mu / rho = {case.mu:.6g} / {case.rho:.6g})
""", scene, "constant")
    foam_file(out / "constant" / "g", "uniformDimensionedVectorField", "g", f"""
dimensions      [0 1 -2 0 0 0 0];
value           {v3(case.gravity)};
""", scene, "constant")
    if coupled is not None:
        exchange = f"""exchange        coupled;
run             {coupled};
peerTimeout     3;      // s without DATA or heartbeat from the DEM side before giving up (the
                        // survivor must exit within 5 s of a kill: 3 s + 0.25 s wait slice + exit)
connectTimeout  120;    // s to wait for the DEM side at start
"""
    else:
        exchange = f"""exchange        {"uniformRate" if case.eps_rate != 0 else "none"};
epsRate         {case.eps_rate:.12g};
"""
    foam_file(out / "constant" / "couplingProperties", "dictionary", "couplingProperties", f"""
// none: eps_g, beta, beta_up keep the values of 0/ (fixed particle phase, no DEM process);
// uniformRate: eps_g changes by epsRate (1/s) everywhere (check of the d(eps)/dt term);
// coupled: exchanged with the DEM side of run `run` every step (coupling/PROTOCOL.md).
{exchange}// d(eps_g)/dt in continuity (false only for the study of what the term does)
voidageRateInContinuity {"true" if case.voidage_rate else "false"};
// Stop after this many steps (0: run to endTime); --max-steps of generate_case.py.
maxSteps        {max_steps};
// Uniform superficial velocity U_s at these patches; the solver sets U_b = U_s / eps_g,b each step.
superficialInlets
{{
{"" if case.y_ends == "periodic" else f"    inlet       {inlet_function(case)};{chr(10)}"}}}
""", scene, "constant")
    info = {"scene": str(scene_path), "kind": case.kind, "origin": case.origin, "dx": case.dx,
            "cells": case.cells, "n_procs": case.n_procs, "jet_model": case.jet_model}
    if case.kind == "jet_bed":
        tris, nseg = bed_stl(case)
        bad = check_closed(tris)
        if bad:
            raise RuntimeError(f"internal error: bed STL is not closed ({bad} unmatched edges)")
        write_stl(out / "constant" / "triSurface" / "bed.stl", "bed", tris)
        foam_file(out / "system" / "snappyHexMeshDict", "dictionary", "snappyHexMeshDict", snappy_dict(case), scene, "system")
        if case.jet_model == "EB":
            foam_file(out / "system" / "surfaceFeatureExtractDict", "dictionary", "surfaceFeatureExtractDict", feature_dict(case), scene, "system")
        foam_file(out / "system" / "topoSetDict", "dictionary", "topoSetDict", topo_set_dict(case), scene, "system")
        if case.jets:
            foam_file(out / "system" / "createPatchDict", "dictionary", "createPatchDict", create_patch_dict(case), scene, "system")
        info.update({
            "bed_width": case.width, "bed_max_depth": case.max_depth, "stl_triangles": len(tris),
            "tap_elevation": case.tap_elevation, "jet_diameter": case.jet_diameter,
            "jet_velocity": case.jet_velocity, "window_cells": case.window_cells, "duct_cells": case.duct_cells,
            "jets": [{"name": j.name, "axis_y": j.axis[0], "axis_z": j.axis[1], "window_y": j.window_y,
                      "window_z": j.window_z, "duct_y": j.duct_y if case.jet_model == "EB" else None,
                      "duct_z": j.duct_z if case.jet_model == "EB" else None,
                      "nominal_y": j.elevation, "nominal_z": j.depth} for j in case.jets],
        })
    fields(case, scene, out)
    if coupled is not None:
        (out / "Allrun").write_text(allrun(case, solver, coupled))
        (out / "Allrun").chmod(0o755)
        info["coupled_run"] = coupled
    (out / "case.json").write_text(json.dumps(info, indent=1) + "\n")
    return info


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scene", type=Path)
    ap.add_argument("case_dir", type=Path)
    ap.add_argument("--dx", type=float, help="override the grid spacing (domain kept; counts must come out whole)")
    ap.add_argument("--jets", choices=["EB", "flow", "none"], help="override fluid.jets.model")
    ap.add_argument("--np", type=int, help="override fluid.n_procs")
    ap.add_argument("--solver", default="jetbedFoam")
    ap.add_argument("--coupled", metavar="NAME", help="coupled case for run NAME: exchange coupled, and an Allrun")
    ap.add_argument("--fixed-dt", type=float, metavar="DT", help="constant time step DT (s) instead of the Courant-limited one")
    ap.add_argument("--monitor-every", type=int, default=1, metavar="N", help="evaluate and write the monitors every N steps (default 1)")
    ap.add_argument("--monitor-time", type=float, metavar="T", help="evaluate and write the monitors every T seconds of simulated time instead of every N steps")
    ap.add_argument("--initial-dt", type=float, metavar="DT", help="first step DT (s) of the Courant-limited step control (default the scene's dt, its largest step)")
    ap.add_argument("--probes", type=Path, metavar="FILE", help="sample U at the points of FILE (one 'x y z' in m per line), every --monitor-every steps")
    ap.add_argument("--max-steps", type=int, default=0, metavar="K",
                    help="stop the solver after K time steps, writing the last one's fields (default 0: run to end_time)")
    ap.add_argument("--control-only", action="store_true",
                    help="rewrite only system/controlDict of an existing case made by this script (the mesh is kept)")
    args = ap.parse_args(argv)
    try:
        if args.coupled is not None and not re.fullmatch(r"[A-Za-z0-9_-]{1,64}", args.coupled):
            raise SceneError(f"--coupled {args.coupled!r}: run names are letters, digits, _ and -, at most 64 characters")
        if args.fixed_dt is not None and not (math.isfinite(args.fixed_dt) and args.fixed_dt > 0):
            raise SceneError(f"--fixed-dt {args.fixed_dt}: allowed > 0 (s)")
        for key, v in (("--monitor-time", args.monitor_time), ("--initial-dt", args.initial_dt)):
            if v is not None and not (math.isfinite(v) and v > 0):
                raise SceneError(f"{key} {v}: allowed > 0 (s)")
        if args.initial_dt is not None and args.fixed_dt is not None:
            raise SceneError("--initial-dt: only with the Courant-limited step (without --fixed-dt)")
        if args.monitor_every < 1:
            raise SceneError(f"--monitor-every {args.monitor_every}: allowed >= 1")
        if args.max_steps < 0:
            raise SceneError(f"--max-steps {args.max_steps}: allowed 0 (run to end_time) or >= 1")
        probes = read_probes(args.probes) if args.probes is not None else None
        case, _ = read_case(args.scene, args.dx, args.jets, args.np)
        if args.control_only:
            if not (args.case_dir / "case.json").exists():
                raise SceneError(f"--control-only: {args.case_dir} is no case made by generate_case.py (no case.json)")
            cp_every = case.checkpoint_every if args.coupled is not None else 0
            foam_file(args.case_dir / "system" / "controlDict", "dictionary", "controlDict",
                      control_dict(case, args.solver, cp_every, args.fixed_dt, args.monitor_every, probes,
                                   args.initial_dt, args.monitor_time),
                      args.scene.resolve().name, "system")
            print(f"generate_case: rewrote {args.case_dir / 'system' / 'controlDict'}")
            return 0
        info = write_case(case, args.scene.resolve(), args.case_dir, args.solver, args.coupled,
                          args.fixed_dt, args.monitor_every, probes, args.max_steps,
                          args.initial_dt, args.monitor_time)
    except SceneError as e:
        print(f"generate_case: {args.scene}: {e}", file=sys.stderr)
        return 2
    n = case.cells
    print(f"generate_case: {case.kind} case in {args.case_dir}: grid {n[0]}x{n[1]}x{n[2]} = {n[0]*n[1]*n[2]} cells, dx = {case.dx:.6g} m, origin {case.origin}")
    if case.kind == "jet_bed":
        print(f"generate_case: bed W = {case.width} m, D_mx = {case.max_depth} m, jets {case.jet_model}, STL {info['stl_triangles']} triangles")
        for j in info["jets"]:
            print(f"generate_case: {j['name']}: axis y = {j['axis_y']:.6g} (nominal {j['nominal_y']}), z = {j['axis_z']:.6g} (nominal {j['nominal_z']}), "
                  f"window {case.window_cells}x{case.window_cells} faces" + (f", duct {case.duct_cells}x{case.duct_cells} cells" if case.jet_model == "EB" else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
