#!/usr/bin/env python3
"""Report of a coupled run: bed pressure drop against the buoyant weight per unit area.

usage: coupled_report.py SCENE RUN_DIR FLUID WALL_S

Reference: a fluidized bed carries its buoyant weight, dp = N m (1 - rho_g/rho_p) g / A, with
A the column cross-section (box scenes). The measured pressure drop is the inlet-plane average
minus the outlet-plane average, time-averaged over the second half of the run.
"""
import csv
import math
import sys
import tomllib
from pathlib import Path


def series(path, col):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [(float(r["Time"]), float(r[col])) for r in rows]


def main():
    scene_path, run_dir, fluid, wall = sys.argv[1], Path(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    scene = tomllib.load(open(scene_path, "rb"))
    fl = scene["fluid"]
    mon = run_dir / "fluid" / "monitors"
    pin = series(mon / "inletPressure.csv", "areaAverage(p)")
    pout = dict(series(mon / "outletPressure.csv", "areaAverage(p)"))
    t_end = pin[-1][0]
    dp = [(t, p - pout.get(t, float("nan"))) for t, p in pin if t >= 0.5 * t_end and t in pout]
    mean_dp = sum(v for _, v in dp) / max(len(dp), 1)
    n, d, rho_p = 0, 0.0, 0.0
    for ins in scene["insert"]:
        n += ins.get("count", 1)
        d, rho_p = ins["diameter"], ins["density"]
    box = [w for w in scene["walls"] if w["type"] == "box"][0]
    area = (box["hi"][0] - box["lo"][0]) * (box["hi"][2] - box["lo"][2])
    m = rho_p * math.pi / 6 * d**3
    g = 9.81
    ref = n * m * (1 - fl["density"] / rho_p) * g / area
    rel = (mean_dp - ref) / ref
    dem_rows = list(csv.DictReader(open(run_dir / "dem" / "coupling.csv")))
    ex = sum(float(r["exchange_s"]) for r in dem_rows)
    print(f"coupled run {scene['name']} (fluid side: {fluid})")
    print(f"  simulated time        {t_end:.4f} s in {len(dem_rows)} fluid steps, wall {wall:.1f} s")
    print(f"  bed pressure drop     {mean_dp:.2f} Pa (mean over t >= {0.5 * t_end:.3f} s, {len(dp)} samples)")
    print(f"  buoyant weight / area {ref:.2f} Pa")
    print(f"  relative difference   {100 * rel:+.2f} %")
    print(f"  DEM-side exchange     {ex:.2f} s ({100 * ex / max(wall, 1e-9):.1f} % of wall time)")


if __name__ == "__main__":
    main()
