#!/usr/bin/env python3
"""Resume point of an interrupted coupled run (used by scripts/run_coupled.sh).

    python3 scripts/coupled_resume.py find  RUN_DIR native|openfoam
    python3 scripts/coupled_resume.py prune RUN_DIR native|openfoam K

`find` prints `K T FLUID_REF` for the latest fluid step K > 0 that both sides have a
checkpoint of: the DEM side's dem/checkpoints/step_K.{bin,txt} (the .txt, written last, holds
`fluid_step K` and `t T`), and the fluid side's fluid/checkpoint/step_K.bin (native; FLUID_REF
is that path) or an OpenFOAM time folder whose uniform/couplingStep says `step K;` (FLUID_REF is
the time folder's name; with a decomposed case every processor*/ must have it). It exits 1 with
the reason on stderr when there is none.

`prune` removes what the interrupted run wrote after step K, so the resumed run's checkpoints
and time folders are the only ones past K: DEM step checkpoints > K, native step checkpoints
> K, OpenFOAM time folders later than step K's (serial and processor*/) and monitor folders
postProcessing/*/TIME started later.
"""
import re
import shutil
import sys
from pathlib import Path


def dem_steps(run: Path) -> dict:
    out = {}
    for txt in (run / "dem" / "checkpoints").glob("step_*.txt"):
        if not txt.with_suffix(".bin").is_file():
            continue
        kv = dict(line.split(None, 1) for line in txt.read_text().splitlines() if " " in line)
        try:
            k, t = int(kv["fluid_step"]), float(kv["t"])
        except (KeyError, ValueError):
            continue
        out[k] = t
    return out


def native_steps(run: Path) -> dict:
    out = {}
    for b in (run / "fluid" / "checkpoint").glob("step_*.bin"):
        m = re.fullmatch(r"step_(\d+)\.bin", b.name)
        if m:
            out[int(m.group(1))] = str(b)
    return out


def _is_time(name: str) -> bool:
    try:
        float(name)
        return True
    except ValueError:
        return False


def _foam_steps_in(root: Path) -> dict:
    """step -> time name for the time folders of one case root (serial or processorN)."""
    out = {}
    if not root.is_dir():
        return out
    for d in root.iterdir():
        f = d / "uniform" / "couplingStep"
        if not (d.is_dir() and _is_time(d.name) and f.is_file()):
            continue
        m = re.search(r"^\s*step\s+(\d+)\s*;", f.read_text(), re.M)
        if m:
            out[int(m.group(1))] = d.name
    return out


def foam_roots(run: Path) -> list:
    case = run / "fluid"
    procs = sorted(case.glob("processor[0-9]*"))
    return procs if procs else [case]


def foam_steps(run: Path) -> dict:
    per_root = [_foam_steps_in(r) for r in foam_roots(run)]
    common = set(per_root[0])
    for s in per_root[1:]:
        common &= set(s)
    return {k: per_root[0][k] for k in common if all(s[k] == per_root[0][k] for s in per_root)}


def fluid_steps(run: Path, fluid: str) -> dict:
    return native_steps(run) if fluid == "native" else foam_steps(run)


def find(run: Path, fluid: str) -> int:
    dem = dem_steps(run)
    fl = fluid_steps(run, fluid)
    common = sorted(k for k in set(dem) & set(fl) if k > 0)
    if not common:
        print(
            f"no common checkpoint: DEM side has fluid steps {sorted(dem) or 'none'}, "
            f"{fluid} fluid side has {sorted(fl) or 'none'}",
            file=sys.stderr,
        )
        return 1
    k = common[-1]
    print(k, f"{dem[k]:.9g}", fl[k])
    return 0


def prune(run: Path, fluid: str, k: int) -> int:
    for txt in (run / "dem" / "checkpoints").glob("step_*"):
        m = re.fullmatch(r"step_(\d+)\.(bin|txt)", txt.name)
        if m and int(m.group(1)) > k:
            txt.unlink()
    if fluid == "native":
        for kk, p in native_steps(run).items():
            if kk > k:
                Path(p).unlink()
    else:
        steps = foam_steps(run)
        if k not in steps:
            print(f"prune: no OpenFOAM time folder of step {k}", file=sys.stderr)
            return 1
        t_k = float(steps[k])
        pp = run / "fluid" / "postProcessing"
        later = [r / d.name for r in foam_roots(run) for d in r.iterdir()]
        later += list(pp.glob("*/*")) if pp.is_dir() else []
        for d in later:
            if d.is_dir() and _is_time(d.name) and float(d.name) > t_k:
                shutil.rmtree(d)
    return 0


def main(argv) -> int:
    if len(argv) < 3 or argv[0] not in ("find", "prune") or argv[2] not in ("native", "openfoam"):
        print(__doc__, file=sys.stderr)
        return 2
    run, fluid = Path(argv[1]), argv[2]
    if argv[0] == "find":
        return find(run, fluid)
    if len(argv) != 4:
        print(__doc__, file=sys.stderr)
        return 2
    return prune(run, fluid, int(argv[3]))


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
