"""The resolved case that generate_case.py writes an OpenFOAM case from: `Case` and `Jet`, read
from the JSON of `jetbed scene resolve` (the scene crate validates and derives everything;
nothing is checked or computed here beyond unpacking it), and the cell lists it carries."""
from __future__ import annotations

import json
import math
import os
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
