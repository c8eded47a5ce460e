#!/usr/bin/env python3
"""What d(eps_g)/dt in the gas continuity equation does, measured.

    python3 scripts/study_voidage_rate.py [--end-time 0.3] [--dts 2e-4,5e-5]

Runs the bubbling bed of scenes/validation/fluidized.toml (2,000 beads, U = 0.8 m/s) coupled
with the OpenFOAM side through scripts/run_coupled.sh, with the term in the pressure equation
(Model A, the default) and without it (`[fluid.openfoam] voidage_rate_in_continuity = false`),
at each fluid step size of --dts (the step is capped by `fluid.dt`; the Courant limit 0.5 does
not bind at these speeds). For every run it prints and writes to
target/studies/voidage_rate/results.md:

* the Model A continuity residual |d(eps)/dt + div(phi)| dt, volume-averaged, as jetbedFoam
  prints it every step (mean and max over the run): what the gas volume balance misses;
* the bed pressure drop (inlet - outlet - rho_g g H) mean and standard deviation over the second
  half of the run, and its largest jump between two consecutive steps (pressure spikes);
* the pressure solver's mean GAMG iterations per solve and the largest Courant number;
* whether the run finished, and its wall time.
"""
import argparse
import math
import re
import subprocess
import sys
import csv
import time
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def series(path, col):
    """(Time, value) pairs of a fluid side's monitor CSV."""
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return [(float(r["Time"]), float(r[col])) for r in rows]


RHO_G, G, H = 1.2, 9.81, 0.1


def run(name: str, dt: float, with_term: bool, end: float):
    text = (ROOT / "scenes/validation/fluidized.toml").read_text()
    text = text.replace('name = "val_fluidized"', f'name = "{name}"')
    text = re.sub(r"(?m)^end_time = .*$", f"end_time = {end}", text, count=1)
    text = re.sub(r"(?m)^write_interval = .*$", f"write_interval = {end}", text, count=1)
    text = re.sub(r"(?m)^dt = .*$", f"dt = {dt}", text, count=1)
    text += f"\n[fluid.openfoam]\nvoidage_rate_in_continuity = {'true' if with_term else 'false'}\n"
    tomllib.loads(text)
    scene = ROOT / "target/studies/voidage_rate" / f"{name}.toml"
    scene.parent.mkdir(parents=True, exist_ok=True)
    scene.write_text(text)
    t0 = time.time()
    p = subprocess.run(["bash", "scripts/run_coupled.sh", str(scene), "--fluid", "openfoam", "--force"],
                       cwd=ROOT, capture_output=True, text=True)
    wall = time.time() - t0
    rdir = ROOT / "target/runs" / name
    log = (rdir / "fluid.log").read_text() if (rdir / "fluid.log").exists() else ""
    cont = [float(x) for x in re.findall(r"continuity error: sum local = (\S+)", log)]
    iters = [int(x) for x in re.findall(r"Solving for p, .*No Iterations (\d+)", log)]
    co = [float(x) for x in re.findall(r"Courant Number max: (\S+)", log)]
    row = {"name": name, "dt": dt, "term": with_term, "ok": p.returncode == 0, "wall": wall,
           "cont_mean": sum(cont) / len(cont) if cont else math.nan, "cont_max": max(cont, default=math.nan),
           "iters": sum(iters) / len(iters) if iters else math.nan, "co": max(co, default=math.nan)}
    mon = rdir / "fluid/monitors"
    if (mon / "inletPressure.csv").exists():
        pin = series(mon / "inletPressure.csv", "areaAverage(p)")
        pout = dict(series(mon / "outletPressure.csv", "areaAverage(p)"))
        dp = [(t, v - pout.get(t, 0.0) - RHO_G * G * H) for t, v in pin]
        t_end = dp[-1][0]
        w = [v for t, v in dp if t >= 0.5 * t_end]
        m = sum(w) / len(w)
        row.update(dp_mean=m, dp_sd=math.sqrt(sum((v - m) ** 2 for v in w) / len(w)),
                   dp_jump=max(abs(b[1] - a[1]) for a, b in zip(dp, dp[1:])), t_end=t_end, steps=len(dp))
    if not row["ok"]:
        row["error"] = (p.stderr or p.stdout).strip().splitlines()[-1:]
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--end-time", type=float, default=0.3)
    ap.add_argument("--dts", default="2e-4,5e-5")
    a = ap.parse_args()
    rows = []
    for dt in [float(x) for x in a.dts.split(",")]:
        for term in (True, False):
            name = f"study_epsrate_{'on' if term else 'off'}_{dt:g}".replace("-", "m").replace(".", "p")
            r = run(name, dt, term, a.end_time)
            rows.append(r)
            print(r, flush=True)
    head = ("| d(eps)/dt | dt (s) | finished | continuity residual mean / max | dp mean (Pa) | dp sd (Pa) "
            "| largest step-to-step dp jump (Pa) | GAMG iterations / solve | max Co | wall (s) |")
    out = [head, "|" + "---|" * 10]
    for r in rows:
        out.append(f"| {'in' if r['term'] else 'left out'} | {r['dt']:g} | {'yes' if r['ok'] else 'NO: ' + ' '.join(r.get('error', []))} "
                   f"| {r['cont_mean']:.2e} / {r['cont_max']:.2e} | {r.get('dp_mean', math.nan):.2f} | {r.get('dp_sd', math.nan):.2f} "
                   f"| {r.get('dp_jump', math.nan):.2f} | {r['iters']:.2f} | {r['co']:.3f} | {r['wall']:.0f} |")
    text = "\n".join(out) + "\n"
    dest = ROOT / "target/studies/voidage_rate/results.md"
    dest.write_text(text)
    print(text)
    print(f"written {dest.relative_to(ROOT)}")
    return 0 if all(r["ok"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
