#!/usr/bin/env python3
"""Report of a coupled run: bed pressure drop against the buoyant weight per unit area.

usage: coupled_report.py SCENE RUN_DIR FLUID WALL_S

Reference: a fluidized bed carries its buoyant weight, dp = N m (1 - rho_g/rho_p) g / A, with
A the bed cross-section as the fluid side's inlet monitor measures it (the Area column of
inletPressure.csv: the column for box scenes, the cut-cell semi-ellipse for the jet bed). The
measured pressure drop is the inlet-plane average minus the outlet-plane average, time-averaged
over the second half of the run. N is the particle count the DEM side reports in dem.log (the
scene's insert counts if the log has none).

Time split (from dem/coupling.csv, per fluid step): DEM substeps, interpolation of the gas
fields to the particles with the drag law, deposition and sending of the particle fields, and
waiting for the fluid side (its solve plus the channel latency).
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


def dem_log_figures(run_dir):
    """The DEM side's `DEM side figures:` line of dem.log as a dict (empty if absent)."""
    try:
        text = (run_dir / "dem.log").read_text()
    except OSError:
        return {}
    out = {}
    for line in text.splitlines():
        if line.startswith("DEM side figures:"):
            for part in line.split(":", 1)[1].split(","):
                words = part.split()
                if len(words) >= 2:
                    out[words[0]] = words[1]
    return out


def main():
    scene_path, run_dir, fluid, wall = sys.argv[1], Path(sys.argv[2]), sys.argv[3], float(sys.argv[4])
    scene = tomllib.load(open(scene_path, "rb"))
    fl = scene["fluid"]
    mon = run_dir / "fluid" / "monitors"
    pin = series(mon / "inletPressure.csv", "areaAverage(p)")
    area = series(mon / "inletPressure.csv", "Area")[-1][1]
    pout = dict(series(mon / "outletPressure.csv", "areaAverage(p)"))
    t_end = pin[-1][0]
    dp = [(t, p - pout.get(t, float("nan"))) for t, p in pin if t >= 0.5 * t_end and t in pout]
    mean_dp = sum(v for _, v in dp) / max(len(dp), 1)
    n, d, rho_p = 0, 0.0, 0.0
    for ins in scene["insert"]:
        n += ins.get("count", 1)
        d, rho_p = ins["diameter"], ins["density"]
    figures = dem_log_figures(run_dir)
    n = int(figures.get("particles", n))
    m = rho_p * math.pi / 6 * d**3
    g = 9.81
    ref = n * m * (1 - fl["density"] / rho_p) * g / area
    rel = (mean_dp - ref) / ref
    dem_rows = list(csv.DictReader(open(run_dir / "dem" / "coupling.csv")))
    col = lambda name: sum(float(r.get(name) or 0.0) for r in dem_rows)
    dem_s, send_s, wait_s, interp_s = col("dem_s"), col("exchange_s"), col("wait_s"), col("interp_s")
    substeps = col("substeps")
    print(f"coupled run {run_dir.name} of scene {scene['name']} (fluid side: {fluid})")
    print(f"  simulated time        {t_end:.6g} s in {len(dem_rows)} fluid steps, wall {wall:.1f} s")
    print(f"  particles             {n}, {substeps:.0f} DEM substeps")
    print(f"  bed pressure drop     {mean_dp:.2f} Pa (inlet - outlet, mean over t >= {0.5 * t_end:.4g} s, {len(dp)} samples)")
    print(f"  buoyant weight / area {ref:.2f} Pa (bed area {area:.6g} m^2 from the inlet monitor)")
    print(f"  relative difference   {100 * rel:+.2f} %")
    if (mon / "pressureTap.csv").exists():
        tap = series(mon / "pressureTap.csv", "volAverage(p)")
        dtap = [p - pout[t] for t, p in tap if t >= 0.5 * t_end and t in pout]
        if dtap:
            print(f"  tap - outlet          {sum(dtap) / len(dtap):.2f} Pa (pressure-tap volume, same window)")
    loop = dem_s + interp_s + send_s + wait_s
    share = lambda x: 100 * x / max(loop, 1e-9)
    print(f"  coupled steps         {loop:.2f} s of the wall time ({wall - loop:.1f} s before and after them: build, setup, output)")
    print(f"  DEM substeps          {dem_s:.2f} s ({share(dem_s):.1f} % of the coupled steps)")
    print(f"  interpolation + drag  {interp_s:.2f} s ({share(interp_s):.1f} %)")
    print(f"  deposition + send     {send_s:.2f} s ({share(send_s):.1f} %)")
    print(f"  exchange (both)       {interp_s + send_s:.2f} s ({share(interp_s + send_s):.1f} %)")
    print(f"  waiting for the fluid {wait_s:.2f} s ({share(wait_s):.1f} %: its solve and the channel latency)")
    if "particle_steps_per_s" in figures:
        print(f"  DEM particle-steps/s  {float(figures['particle_steps_per_s']):.4g} (substeps only)")
    if "peak_rss_bytes_per_particle" in figures:
        print(f"  DEM peak memory       {float(figures['peak_rss_bytes_per_particle']):.0f} bytes per particle (whole DEM process)")


if __name__ == "__main__":
    main()
