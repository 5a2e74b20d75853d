#!/usr/bin/env python3
"""Side-by-side throughput of triple-decker's DPD (and MD) solver and LAMMPS.

Runs `dpd-solver bench` and LAMMPS (pair_style dpd / dpd/ext, bench/lammps/in.*) on the same
periodic box, number density, dt, cutoff, particle count and step count, repeated --reps times
with the runs interleaved (ours, LAMMPS, ours, LAMMPS, ...), and prints a markdown table with
the median and the spread (min-max) of the particle-steps per second of each.

Only the production loop is timed on both sides: our `wall_s` covers the `steps` timed steps
after `--warmup` untimed ones; for LAMMPS the "Loop time" of the last `run` (after a `run` of
the same number of warm-up steps) is used.

LAMMPS is taken from a Python virtual environment (default .venv-lammps in the repository,
or $LAMMPS_VENV, or --venv) made with
    python3 -m venv .venv-lammps && .venv-lammps/bin/pip install "lammps[mpi]"
which provides bin/lmp and bin/mpirun (MPICH). Nothing of LAMMPS lives in this repository.

Usage:
    python3 bench/compare-lammps.py                      # everything, 3 repetitions
    python3 bench/compare-lammps.py --sizes small --reps 5 --cores 2
    python3 bench/compare-lammps.py --cases dpd-k1 --omp --json-out /tmp/res.json
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
LMP_DIR = HERE / "lammps"

DENSITY = 3.0
SIZES = {
    # name: box edges (n = 3: 2,400 and 37,500 particles)
    "small": (20.0, 10.0, 4.0),
    "large": (50.0, 25.0, 10.0),
}
# case: (LAMMPS input, extra LAMMPS -var, our binary key, our extra args)
CASES = {
    "dpd-k1": ("in.dpd", [], "dpd", ["--fluid", "table1", "--k", "1"]),
    "dpd-k0.221": ("in.dpd-ext", ["k", "0.221"], "dpd", ["--fluid", "table1"]),
    "md-lj-tstat": ("in.md-lj-tstat", [], "md", ["--fluid", "table1"]),
}


def die(msg: str) -> None:
    print(f"compare-lammps: error: {msg}", file=sys.stderr)
    sys.exit(2)


def loadavg() -> str:
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "?"


def time_v() -> str | None:
    p = Path("/usr/bin/time")
    return str(p) if p.exists() else None


def parse_time_v(text: str) -> dict:
    out = {}
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", text)
    if m:
        out["max_rss_kb"] = int(m.group(1))
    m = re.search(r"Percent of CPU this job got: (\d+)%", text)
    if m:
        out["cpu_percent"] = int(m.group(1))
    return out


def run(cmd: list[str], env: dict | None = None, cwd: str | None = None, timeout: float = 3600):
    """Run a command under /usr/bin/time -v (if present); return (stdout, stderr, time-v dict)."""
    tv = time_v()
    with tempfile.NamedTemporaryFile("r", suffix=".time", delete=False) as tf:
        tpath = tf.name
    full = ([tv, "-v", "-o", tpath] + cmd) if tv else cmd
    p = subprocess.run(full, capture_output=True, text=True, env=env, cwd=cwd, timeout=timeout)
    tinfo = parse_time_v(Path(tpath).read_text()) if tv else {}
    os.unlink(tpath)
    if p.returncode != 0:
        raise RuntimeError(
            f"command failed ({p.returncode}): {' '.join(cmd)}\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}"
        )
    return p.stdout, p.stderr, tinfo


class Lammps:
    def __init__(self, venv: Path):
        self.venv = venv
        self.lmp = venv / "bin" / "lmp"
        self.mpirun = None
        for name in ("mpirun", "mpiexec"):
            c = venv / "bin" / name
            if c.exists():
                self.mpirun = c
                break
        if not self.lmp.exists():
            die(
                f"LAMMPS not found: {self.lmp} does not exist.\n"
                f"  Install it outside the repository with\n"
                f"    python3 -m venv {venv} && {venv}/bin/pip install \"lammps[mpi]\"\n"
                f"  or point --venv / $LAMMPS_VENV at an existing one."
            )
        if self.mpirun is None:
            die(f"no mpirun/mpiexec in {venv}/bin (install \"lammps[mpi]\", which brings MPICH)")
        try:
            h = subprocess.run([str(self.lmp), "-h"], capture_output=True, text=True, timeout=120)
        except Exception as e:  # noqa: BLE001
            die(f"cannot run {self.lmp}: {e}")
        self.help = h.stdout
        for pkg in ("DPD-BASIC",):
            if pkg not in self.help:
                die(f"this LAMMPS build lacks the {pkg} package")
        self.has_omp = "OPENMP" in self.help
        m = re.search(r"Large-scale Atomic/Molecular Massively Parallel Simulator - (.+)", self.help)
        self.version = m.group(1).strip() if m else "?"

    def bench(self, inp: str, extra_vars: list[str], box, natoms: int, steps: int, warmup: int,
              seed: int, ranks: int, omp_threads: int = 0) -> dict:
        with tempfile.TemporaryDirectory(prefix="lmpbench.") as d:
            log = Path(d) / "log.lammps"
            vars_ = ["lx", box[0], "ly", box[1], "lz", box[2], "natoms", natoms,
                     "steps", steps, "warmup", warmup, "seed", seed] + extra_vars
            vargs = []
            for k, v in zip(vars_[::2], vars_[1::2]):
                vargs += ["-var", str(k), f"{v:g}" if isinstance(v, float) else str(v)]
            env = dict(os.environ)
            env["OMP_NUM_THREADS"] = str(max(omp_threads, 1))
            if omp_threads > 0:
                # libgomp's default busy-waiting collapses on a shared, oversubscribed machine
                # (about 10x slower here); sleep-waiting threads are the fair setting there.
                env.setdefault("OMP_WAIT_POLICY", "passive")
            cmd = [str(self.mpirun), "-np", str(ranks), str(self.lmp), "-in", str(LMP_DIR / inp),
                   "-log", str(log), "-screen", "none", "-nocite"] + vargs
            if omp_threads > 0:
                cmd += ["-sf", "omp", "-pk", "omp", str(omp_threads)]
            _, _, tinfo = run(cmd, env=env, cwd=d)
            text = log.read_text()
        loops = re.findall(
            r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
        if not loops:
            raise RuntimeError(f"no 'Loop time' in LAMMPS log of {inp}")
        t, procs, nsteps, n = loops[-1]
        t, nsteps, n = float(t), int(nsteps), int(n)
        cpu = re.findall(r"([\d.]+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads", text)
        mem = re.findall(r"Per MPI rank memory allocation \(min/avg/max\) = ([\d.]+) \| ([\d.]+) \| ([\d.]+) Mbytes", text)
        temps = re.findall(r"^\s+\d+\s+([\d.eE+-]+)\s+[\d.eE+-]+\s*$", text, re.M)
        return {
            "particles": n,
            "steps": nsteps,
            "wall_s": t,
            "mps": n * nsteps / t / 1e6,
            "cpu_use_percent": float(cpu[-1][0]) if cpu else None,
            "mem_per_rank_mb_avg": float(mem[-1][1]) if mem else None,
            "final_temp": float(temps[-1]) if temps else None,
            **tinfo,
        }


def ours_bench(binary: Path, extra: list[str], box, steps: int, warmup: int, seed: int,
               threads: int, kernel: str | None = None) -> dict:
    cmd = [str(binary), "bench", *extra, "--box", ",".join(f"{x:g}" for x in box),
           "--steps", str(steps), "--warmup", str(warmup), "--threads", str(threads),
           "--seed", str(seed), "--json"]
    env = None
    if kernel:
        env = dict(os.environ)
        env["TRIPLE_DECKER_SIMD"] = kernel
    out, _, tinfo = run(cmd, env=env)
    r = json.loads(out)
    return {
        "particles": r["particles"],
        "steps": r["steps"],
        "wall_s": r["wall_s"],
        "mps": r["particle_steps_per_s"] / 1e6,
        "bytes_per_particle_reported": r.get("bytes_per_particle"),
        "final_temp": r.get("temperature"),
        "kernel": r.get("kernel"),
        **tinfo,
    }


def supports_bench(binary: Path | None) -> bool:
    if binary is None or not binary.exists():
        return False
    try:
        p = subprocess.run([str(binary), "bench", "--help"], capture_output=True, text=True,
                           timeout=60)
    except Exception:  # noqa: BLE001
        return False
    return p.returncode == 0


def med_spread(xs: list[float]) -> tuple[float, float, float]:
    return statistics.median(xs), min(xs), max(xs)


def fmt(xs: list[float]) -> str:
    if not xs:
        return "—"
    m, lo, hi = med_spread(xs)
    return f"{m:.3f} ({lo:.3f}–{hi:.3f})"


def main() -> None:
    repo = Path(__file__).resolve().parent.parent
    tgt = Path(os.environ.get("CARGO_TARGET_DIR", repo / "target"))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[1],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--venv", type=Path,
                    default=Path(os.environ.get("LAMMPS_VENV", repo / ".venv-lammps")),
                    help="virtual environment with lammps[mpi] (default $LAMMPS_VENV or .venv-lammps in the repository)")
    ap.add_argument("--dpd-bin", type=Path, default=tgt / "release" / "dpd-solver",
                    help="our dpd-solver binary (default $CARGO_TARGET_DIR/release/dpd-solver, "
                         "CARGO_TARGET_DIR defaulting to the repository's target/)")
    ap.add_argument("--md-bin", type=Path, default=tgt / "release" / "md-solver",
                    help="our md-solver binary (used only if `md-solver bench --help` works)")
    ap.add_argument("--cases", default="dpd-k1,dpd-k0.221,md-lj-tstat",
                    help="comma list of " + ",".join(CASES))
    ap.add_argument("--sizes", default="small,large", help="comma list of " + ",".join(SIZES))
    ap.add_argument("--cores", default="1,2", help="comma list of core counts (MPI ranks / threads)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions of each measurement")
    ap.add_argument("--steps", type=int, default=2000, help="timed steps (small box)")
    ap.add_argument("--large-steps", type=int, default=None,
                    help="timed steps for the large box (default: --steps)")
    ap.add_argument("--warmup", type=int, default=200, help="untimed warm-up steps (both codes)")
    ap.add_argument("--seed", type=int, default=4242)
    ap.add_argument("--omp", action="store_true",
                    help="also run LAMMPS with 1 MPI rank x N OpenMP threads (-sf omp) for N>1 cores")
    ap.add_argument("--kernels", default="",
                    help="comma list of TRIPLE_DECKER_SIMD values (e.g. off,avx2): run ours once "
                         "per kernel, back to back, and report each (the last in the main table)")
    ap.add_argument("--json-out", type=Path, default=None, help="write all raw runs here")
    ap.add_argument("--from-json", type=Path, default=None,
                    help="do not run anything: print the tables of a saved --json-out file")
    a = ap.parse_args()

    if a.from_json:
        d = json.loads(a.from_json.read_text())
        configs = [(r["case"], r["size"], r["cores"], r["lammps_mode"]) for r in d["runs"]]
        results = {cfg: {"ours": r["ours"], "lammps": r["lammps"],
                         "ours_kernels": r.get("ours_kernels", {})}
                   for cfg, r in zip(configs, d["runs"])}
        loads = d["loadavg"]
        a.reps, a.warmup = d["args"]["reps"], d["args"]["warmup"]
        cases = list(dict.fromkeys(c[0] for c in configs))
        sizes = list(dict.fromkeys(c[1] for c in configs))
        cores = list(dict.fromkeys(c[2] for c in configs))
        skipped = []
        lmp_version = d["lammps_version"]
    else:
        lmp = Lammps(a.venv)
        if not a.dpd_bin.exists():
            die(f"{a.dpd_bin} not found: build it with\n"
                f"  cd {REPO} && CARGO_TARGET_DIR={tgt} cargo build --release -p dpd-solver")
        bins = {"dpd": a.dpd_bin, "md": a.md_bin if supports_bench(a.md_bin) else None}
        cases = [c for c in a.cases.split(",") if c]
        for c in cases:
            if c not in CASES:
                die(f"unknown case {c}")
        skipped = []
        if "md-lj-tstat" in cases and bins["md"] is None:
            skipped.append("md-lj-tstat: `md-solver bench --help` does not work "
                           f"({a.md_bin}); MD comparison skipped")
            cases.remove("md-lj-tstat")
        if a.omp and not lmp.has_omp:
            skipped.append("LAMMPS build has no OPENMP package: -sf omp runs skipped")
            a.omp = False
        sizes = [s for s in a.sizes.split(",") if s]
        cores = [int(c) for c in a.cores.split(",") if c]

        # configurations: (case, size, cores, lammps_mode) with lammps_mode "mpi" or "omp"
        configs = []
        for c in cases:
            for s in sizes:
                for k in cores:
                    configs.append((c, s, k, "mpi"))
                    if a.omp and k > 1:
                        configs.append((c, s, k, "omp"))

        kernels = [k for k in a.kernels.split(",") if k] or [None]
        results = {cfg: {"ours": [], "lammps": [], "ours_kernels": {k: [] for k in kernels if k}}
                   for cfg in configs}
        print(f"# LAMMPS {lmp.version} from {a.venv}; ours: {a.dpd_bin}", file=sys.stderr)
        print(f"# load average at start: {loadavg()}", file=sys.stderr)
        t_start = time.time()
        loads = [loadavg()]
        for rep in range(a.reps):
            for i, cfg in enumerate(configs):
                case, size, k, mode = cfg
                inp, lvars, binkey, extra = CASES[case]
                box = SIZES[size]
                natoms = round(DENSITY * box[0] * box[1] * box[2])
                steps = a.large_steps if (size == "large" and a.large_steps) else a.steps
                seed = a.seed + 7919 * rep
                order = ["ours", "lammps"] if (rep + i) % 2 == 0 else ["lammps", "ours"]
                for who in order:
                    la = loadavg()
                    if who == "ours":
                        if mode == "omp":
                            continue  # our side is the same as the "mpi" row
                        # each kernel in turn, alternating which goes first
                        ks = kernels if rep % 2 == 0 else kernels[::-1]
                        for kern in ks:
                            la = loadavg()
                            r = ours_bench(bins[binkey], extra, box, steps, a.warmup, seed, k,
                                           kern)
                            r["loadavg_before"] = la
                            if kern:
                                results[cfg]["ours_kernels"][kern].append(r)
                            print(f"# rep {rep + 1} {case} {size} {k} cores ours: "
                                  f"{r['mps']:.3f} Mps/s, {r['particles']} particles, "
                                  f"{r.get('kernel')} kernel, load {la}",
                                  file=sys.stderr, flush=True)
                        r = results[cfg]["ours_kernels"][kernels[-1]][-1] if kernels[-1] else r
                        results[cfg]["ours"].append(r)
                        continue
                    else:
                        if mode == "mpi":
                            r = lmp.bench(inp, lvars, box, natoms, steps, a.warmup, seed, ranks=k)
                        else:
                            r = lmp.bench(inp, lvars, box, natoms, steps, a.warmup, seed, ranks=1,
                                          omp_threads=k)
                    r["loadavg_before"] = la
                    results[cfg][who].append(r)
                    print(f"# rep {rep + 1} {case} {size} {k} cores {who}"
                          f"{' (omp)' if who == 'lammps' and mode == 'omp' else ''}: "
                          f"{r['mps']:.3f} Mps/s, {r['particles']} particles, "
                          + (f"{r['kernel']} kernel, " if r.get("kernel") else "")
                          + f"load {la}",
                          file=sys.stderr, flush=True)
                loads.append(loadavg())
        print(f"# load average at end: {loadavg()}; {time.time() - t_start:.0f} s", file=sys.stderr)

        # the omp rows borrow our numbers from the matching mpi row
        for cfg in configs:
            if cfg[3] == "omp":
                for key in ("ours", "ours_kernels"):
                    results[cfg][key] = results[(cfg[0], cfg[1], cfg[2], "mpi")][key]
        lmp_version = lmp.version

    print()
    print(f"Median (min–max) of {a.reps} interleaved runs; Mps/s = 10^6 particle-steps per second "
          f"of wall time in the timed loop; warm-up {a.warmup} steps.")
    print(f"Load average (1/5/15 min) during the runs: {', '.join(loads)}.")
    print()
    print("| case | particles | cores | steps | ours Mps/s | LAMMPS Mps/s | ratio ours/LAMMPS |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for cfg in configs:
        case, size, k, mode = cfg
        o = [r["mps"] for r in results[cfg]["ours"]]
        lm = [r["mps"] for r in results[cfg]["lammps"]]
        n = (results[cfg]["ours"] or results[cfg]["lammps"])[0]["particles"]
        steps = (results[cfg]["ours"] or results[cfg]["lammps"])[0]["steps"]
        ratio = statistics.median(o) / statistics.median(lm) if o and lm else float("nan")
        label = case + (" (LAMMPS 1 rank × OpenMP, -sf omp)" if mode == "omp" else "")
        kl = f"{k}" + (" (1×%d thr)" % k if mode == "omp" else "")
        print(f"| {label} | {n} | {kl} | {steps} | {fmt(o)} | {fmt(lm)} | {ratio:.2f} |")

    # each of our kernels (--kernels), run back to back with the same seed
    if any(results[cfg].get("ours_kernels") for cfg in configs):
        kn = list(next(results[cfg]["ours_kernels"] for cfg in configs
                       if results[cfg].get("ours_kernels")))
        print()
        print("Our kernels (`TRIPLE_DECKER_SIMD`), Mps/s median (min–max), and the ratio of the "
              "medians to LAMMPS':")
        print()
        print("| case | particles | cores | " + " | ".join(f"ours {k}" for k in kn)
              + " | LAMMPS | " + " | ".join(f"{k} / LAMMPS" for k in kn)
              + (f" | {kn[-1]} / {kn[0]}" if len(kn) > 1 else "") + " |")
        print("|---|---:|---:|" + "---:|" * (2 * len(kn) + 1 + (len(kn) > 1)))
        for cfg in configs:
            case, size, k, mode = cfg
            ok = results[cfg].get("ours_kernels") or {}
            lm = [r["mps"] for r in results[cfg]["lammps"]]
            if not ok or not lm or not all(ok.get(x) for x in kn):
                continue
            med = {x: statistics.median(r["mps"] for r in ok[x]) for x in kn}
            n = ok[kn[0]][0]["particles"]
            label = case + (" (LAMMPS 1 rank × OpenMP)" if mode == "omp" else "")
            print(f"| {label} | {n} | {k} | "
                  + " | ".join(fmt([r["mps"] for r in ok[x]]) for x in kn)
                  + f" | {fmt(lm)} | "
                  + " | ".join(f"{med[x] / statistics.median(lm):.2f}" for x in kn)
                  + (f" | {med[kn[-1]] / med[kn[0]]:.2f}" if len(kn) > 1 else "") + " |")

    # load-robust view: particle-steps per CPU-second actually received. LAMMPS: loop time x its
    # "% CPU use" (per MPI task) x tasks; ours: timed wall x the whole process's CPU share from
    # /usr/bin/time -v (includes set-up and warm-up). Busy-waiting (MPI polling, rayon/OpenMP
    # spinning) counts as CPU, so this favours neither side on 1 core and is rough on 2.
    def per_cpu(r, who, ranks):
        if who == "ours":
            c = r.get("cpu_percent")
            return r["mps"] * r["wall_s"] / (r["wall_s"] * c / 100) if c else None
        c = r.get("cpu_use_percent")
        return r["mps"] / (c / 100 * ranks) if c else None

    print()
    print("Per CPU-second received (Mps per CPU-s; median (min–max)):")
    print()
    print("| case | particles | cores | ours | LAMMPS | ratio ours/LAMMPS |")
    print("|---|---:|---:|---:|---:|---:|")
    for cfg in configs:
        case, size, k, mode = cfg
        ranks = k if mode == "mpi" else 1
        o = [x for x in (per_cpu(r, "ours", k) for r in results[cfg]["ours"]) if x]
        lm = [x for x in (per_cpu(r, "lammps", ranks) for r in results[cfg]["lammps"]) if x]
        if not o or not lm:
            continue
        n = results[cfg]["ours"][0]["particles"]
        label = case + (" (LAMMPS -sf omp)" if mode == "omp" else "")
        print(f"| {label} | {n} | {k} | {fmt(o)} | {fmt(lm)} | "
              f"{statistics.median(o) / statistics.median(lm):.2f} |")

    # memory: marginal max-RSS per particle between the two sizes (1 core), and LAMMPS' own count
    print()
    print("| memory (1 core) | case | max RSS small (MB) | max RSS large (MB) | marginal B/particle | self-reported |")
    print("|---|---|---:|---:|---:|---|")
    for case in cases:
        if not ({"small", "large"} <= set(sizes)) or 1 not in cores:
            break
        for who in ("ours", "lammps"):
            rs = results[(case, "small", 1, "mpi")][who]
            rl = results[(case, "large", 1, "mpi")][who]
            if not rs or "max_rss_kb" not in rs[0]:
                continue
            ks = statistics.median(r["max_rss_kb"] for r in rs)
            kl_ = statistics.median(r["max_rss_kb"] for r in rl)
            dn = rl[0]["particles"] - rs[0]["particles"]
            marg = (kl_ - ks) * 1024 / dn
            if who == "ours":
                rep_ = f"{rl[0].get('bytes_per_particle_reported')} B/particle (bytes_per_particle)"
            else:
                mb = rl[0].get("mem_per_rank_mb_avg")
                rep_ = (f"{mb} MB/rank = {mb * 2**20 / rl[0]['particles']:.0f} B/particle "
                        f"(Per MPI rank memory allocation)") if mb else "—"
            print(f"| {who} | {case} | {ks / 1024:.1f} | {kl_ / 1024:.1f} | {marg:.0f} | {rep_} |")

    for s in skipped:
        print(f"\nNote: {s}")
    if a.json_out and not a.from_json:
        a.json_out.write_text(json.dumps(
            {"lammps_version": lmp_version, "loadavg": loads, "args": vars(a) | {
                "venv": str(a.venv), "dpd_bin": str(a.dpd_bin), "md_bin": str(a.md_bin),
                "json_out": str(a.json_out), "from_json": None},
             "runs": [{"case": c, "size": s, "cores": k, "lammps_mode": m, **v}
                      for (c, s, k, m), v in results.items()]}, indent=1))


if __name__ == "__main__":
    main()
