#!/usr/bin/env python3
"""Convert the monitors of a case (OpenFOAM function-object .dat files) to CSV.

    python3 openfoam_case/monitors_to_csv.py CASE_DIR [OUT_DIR]

For every postProcessing/<monitor>/<startTime>/<file>.dat it writes OUT_DIR/<monitor>.csv
(default OUT_DIR = CASE_DIR/monitors): the column names come from the last '#' header line
(e.g. "Time  areaAverage(p)"). Restarts make one continuous series: every .dat file (one per
start-time folder, and <name>_<time>.dat when a restart reused a folder) is a segment, taken in
order of start time then file age; a segment supersedes the rows of the earlier ones from its
first time on (an interrupted run that went on past the restart time is overwritten by the
restarted one), so the times are strictly increasing and none is repeated.
"""
import csv
import sys
from pathlib import Path


def convert(case: Path, out: Path) -> list:
    pp = case / "postProcessing"
    if not pp.is_dir():
        raise SystemExit(f"monitors_to_csv: {pp} does not exist (has the solver run?)")
    out.mkdir(parents=True, exist_ok=True)
    written = []
    for mon in sorted(p for p in pp.iterdir() if p.is_dir()):
        starts = sorted((d for d in mon.iterdir() if d.is_dir()), key=lambda d: float(d.name))
        header, rows = None, []
        for d in starts:
            for dat in sorted(d.glob("*.dat"), key=lambda p: (p.stat().st_mtime, p.name)):
                seg = []
                for line in dat.read_text().splitlines():
                    if line.startswith("#"):
                        cols = line[1:].split("\t") if "\t" in line else line[1:].split()
                        cols = [c.strip() for c in cols if c.strip()]
                        if cols and cols[0] == "Time":
                            header = cols
                        continue
                    vals = line.split()
                    if not vals:
                        continue
                    try:
                        t = float(vals[0])
                    except ValueError:
                        continue
                    if seg and t <= float(seg[-1][0]):
                        continue
                    seg.append(vals)
                if not seg:
                    continue
                t0 = float(seg[0][0])
                rows = [r for r in rows if float(r[0]) < t0] + seg
        if header is None or not rows:
            continue
        path = out / f"{mon.name}.csv"
        with open(path, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(header if len(header) == len(rows[0]) else [f"c{i}" for i in range(len(rows[0]))])
            w.writerows(rows)
        written.append(path)
    return written


if __name__ == "__main__":
    if len(sys.argv) not in (2, 3):
        raise SystemExit(__doc__)
    case = Path(sys.argv[1])
    out = Path(sys.argv[2]) if len(sys.argv) == 3 else case / "monitors"
    for p in convert(case, out):
        print(f"monitors_to_csv: wrote {p}")
