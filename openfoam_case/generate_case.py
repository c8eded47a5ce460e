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
import shutil
import sys
from pathlib import Path

from case_model import Case, SceneError, read_case, taylor_green_cells
from case_geometry import bed_stl, check_closed, write_stl
from case_dicts import (block_mesh_dict, control_dict, create_patch_dict, decompose_dict,
                        feature_dict, foam_file, fv_schemes, fv_solution, snappy_dict,
                        topo_set_dict, v3)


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


def decompose_step(n: int, blocks: list | None, run_sh: Path) -> str:
    """The Allrun lines that decompose a case for n processors: the `simple` method along y,
    or, with `blocks` (DEM ranks paired with processors), jetbedDecompose's cell list for the
    `manual` method, so that processor b holds block b's cells."""
    def step(name: str, options: str = "") -> str:
        return (f'"{run_sh}" {name} {options}-case . > log.{name} 2>&1 || {{ echo "Allrun: {name} failed (log.{name})" >&2; '
                f'tail -n 20 log.{name} >&2; exit 1; }}')
    if blocks is None:
        pre, method, coeffs = "", "simple", f"n (1 {n} 1);"
    else:
        pre, method, coeffs = step("jetbedDecompose") + "\n", "manual", 'dataFile \\"cellDecomposition\\";'
    return (pre + f'sed -i -E "s/^numberOfSubdomains .*/numberOfSubdomains {n};/; s/^method .*/method          {method};/; '
            f's/^coeffs .*/coeffs          {{ {coeffs} }}/" system/decomposeParDict\n' + step("decomposePar", "-force "))


def parse_blocks(text: str, case: Case) -> list:
    """`--blocks AXIS:L0,L1,...,LP[;AXIS:...]` (each AXIS x, y or z at most once; its layers
    rising from 0 to the grid's count along AXIS; axes not named are not cut; the product of
    the boxes along the axes = fluid.n_procs): the layer bounds along x, y and z."""
    cuts = [[0, n] for n in case.cells]
    named = set()
    allowed = (f"allowed AXIS:L0,...,LP[;AXIS:...] with each AXIS x, y or z at most once and its layers "
               f"rising from 0 to the grid's cell count along AXIS (grid {case.cells})")
    for item in text.split(";"):
        axis_name, _, rest = item.partition(":")
        axis = {"x": 0, "y": 1, "z": 2}.get(axis_name.strip())
        try:
            layers = [int(v) for v in rest.split(",")]
        except ValueError:
            layers = []
        n = case.cells[axis] if axis is not None else 0
        if (axis is None or axis in named or len(layers) < 2 or layers[0] != 0 or layers[-1] != n
                or any(b <= a for a, b in zip(layers, layers[1:]))):
            raise SceneError(f"--blocks {text!r}: {allowed}")
        named.add(axis)
        cuts[axis] = layers
    boxes = (len(cuts[0]) - 1) * (len(cuts[1]) - 1) * (len(cuts[2]) - 1)
    if boxes != case.n_procs:
        raise SceneError(f"--blocks {text!r}: {boxes} blocks for {case.n_procs} processors (--np): "
                         "allowed one block per processor")
    return cuts


def allrun(case: Case, solver: str, run: str, blocks: list | None = None) -> str:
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
{decompose_step(n, blocks, run_sh)}
else
    if [ ! -d processor0 ]; then
        # moved from another processor count: time $RESUME was reconstructed, decompose it anew
{decompose_step(n, blocks, run_sh)}
    fi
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


def blocks_entry(blocks: list | None) -> str:
    """The `blocks` entry of system/couplingGrid (empty without blocks): the layer bounds along
    x, y and z; processor b = ix + Px (iy + Py iz) exchanges its box's cells with DEM rank b."""
    if blocks is None:
        return ""
    lists = "\n".join(f"    {name}       ({' '.join(str(v) for v in cuts)});"
                      for name, cuts in zip("xyz", blocks))
    return f"""// Paired: processor b = ix + Px (iy + Py iz) exchanges the cells of its box (layers
// [x[ix], x[ix+1]) along x, and so on) with DEM rank b.
blocks
{{
{lists}
}}
"""


def write_decomposition(case: Case, scene: str, out: Path, blocks: list | None) -> None:
    """What the case's processor count and the DEM ranks' boxes decide, besides the Allrun:
    system/couplingGrid (with the boxes' `blocks`) and system/decomposeParDict."""
    n = case.cells
    foam_file(out / "system" / "couplingGrid", "dictionary", "couplingGrid", f"""
// The coupling grid both sides agree on (docs/design.md, "Two processes, one grid"); the blockMesh background grid.
origin  {v3(case.origin)};
dx      {case.dx:.12g};
cells   ({n[0]} {n[1]} {n[2]});
{blocks_entry(blocks)}""", scene, "system")
    foam_file(out / "system" / "decomposeParDict", "dictionary", "decomposeParDict", decompose_dict(case), scene, "system")


def redecompose(case: Case, scene_path: Path, out: Path, solver: str, coupled: str, blocks: list | None) -> None:
    """An existing coupled case moved to `case.n_procs` processors (and the DEM ranks' boxes
    `blocks`): rewrites system/couplingGrid, system/decomposeParDict and the Allrun, whose
    resume then decomposes the reconstructed time anew; the mesh, fields and controlDict stay."""
    if not (out / "case.json").exists():
        raise SceneError(f"--redecompose: {out} is no case made by generate_case.py (no case.json)")
    write_decomposition(case, scene_path.name, out, blocks)
    (out / "Allrun").write_text(allrun(case, solver, coupled, blocks))
    info = json.loads((out / "case.json").read_text())
    info["n_procs"] = case.n_procs
    (out / "case.json").write_text(json.dumps(info, indent=1) + "\n")


def write_case(case: Case, scene_path: Path, out: Path, solver: str, coupled: str | None = None,
               fixed_dt: float | None = None, monitor_every: int = 1, probes: list | None = None,
               max_steps: int = 0, initial_dt: float | None = None, monitor_time: float | None = None,
               blocks: list | None = None):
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
    write_decomposition(case, scene, out, blocks)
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
        (out / "Allrun").write_text(allrun(case, solver, coupled, blocks))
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
    ap.add_argument("--blocks", metavar="AXIS:L0,...,LP[;AXIS:...]",
                    help="coupled case whose processors each exchange their own box of grid cells with a DEM rank: "
                         "the layer bounds along each cut axis, processor b = ix + Px (iy + Py iz) holding box b "
                         "(jetbedDecompose, decomposePar's manual method; jetbed couple --ranks N [--grid G])")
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
    ap.add_argument("--redecompose", action="store_true",
                    help="an existing coupled case moved to --np processors (and --blocks): rewrite only couplingGrid, "
                         "decomposeParDict and the Allrun, whose --resume decomposes the reconstructed time anew")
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
        blocks = parse_blocks(args.blocks, case) if args.blocks is not None else None
        if blocks is not None and args.coupled is None:
            raise SceneError("--blocks: only for a coupled case (--coupled NAME)")
        if args.redecompose:
            if args.coupled is None:
                raise SceneError("--redecompose: only for a coupled case (--coupled NAME)")
            redecompose(case, args.scene.resolve(), args.case_dir, args.solver, args.coupled, blocks)
            print(f"generate_case: {args.case_dir} decomposed for {case.n_procs} processor(s) at its next --resume")
            return 0
        info = write_case(case, args.scene.resolve(), args.case_dir, args.solver, args.coupled,
                          args.fixed_dt, args.monitor_every, probes, args.max_steps,
                          args.initial_dt, args.monitor_time, blocks)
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
