#!/usr/bin/env python3
"""Issue-3 benchmark: the drive chain of bench/chain/generate.py, hlc vs scipy vs CasADi.

For every N (segments; 2N states) in one run:

hlc     build, in a fresh interpreter with a fresh build cache (``XDG_CACHE_HOME=<tmp>``):
          front end   `hlc.driver.front_end` (parse, flatten, balance)
          passes      to_dae (aliases, symengine DAE) + reassemble (structural analysis,
                      index reduction, BLT, blocks) = `plan_model` minus the front end
          codegen     `hlc.codegen.generate`
          C compile   cold: the runtime library (`libhlcrt.a`, the same for every model) and the
                      model's own files (compile + link), both into the empty cache
          rebuild     `hlc build FILE -o EXE` run again (a new process, warm cache): the whole
                      pipeline up to C, then a cache hit instead of the C compiler
          source-cache rebuild   `hlc build FILE -o EXE` again, served by the source-level
                      cache: median of 3, no pipeline at all
          cold end-to-end        `hlc build FILE -o EXE` with an empty cache (the runtime
                      library compiles on the second core while the front end runs)
        simulation: the built shared library loaded in this process (`hlc.api`), outputs = the
        2N states, best wall time of --repeats runs, and CVODE's statistics
scipy   `solve_ivp(method="BDF")`, vectorized numpy rhs + analytic sparse (CSC) Jacobian
CasADi  `casadi.integrator("F", "cvodes", ...)` on SX expressions (AD Jacobian, csparse)

All three integrate t = 0..--stop-time with rtol = --tolerance and atol = --atol-factor x
--tolerance (default 0.1: hlc's runtime sets atol = 0.1 x tolerance x nominal since 94e50e9,
and every nominal here is 1) and report --interval output points.  The
final states are compared (normwise relative difference per quantity, phi and w, the larger
one shown), and for N <= --ref-max against a tight CasADi run (tolerance 1e-10).

    .venv/bin/python bench/chain/run.py                         # N = 10, 100, 1000, 3000
    .venv/bin/python bench/chain/run.py --sizes 10 100 --repeats 1
    .venv/bin/python bench/chain/run.py --profile-build 300     # cProfile of the hlc stages
    .venv/bin/python bench/chain/run.py --json out.json         # also keep the raw numbers
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import math
import os
import platform
import pstats
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(HERE))

import generate  # noqa: E402
import reference  # noqa: E402

SIZES = (10, 100, 1000, 3000)
GOAL_SCIPY_RATIO = 30.0
GOAL_BUILD_N, GOAL_BUILD_SECONDS = 1000, 15.0
HLC = ROOT / ".venv" / "bin" / "hlc"


# ---- hlc build stages (child process) ---------------------------------------------------------

def build_child(path: Path, out: Path, profile: bool = False) -> None:
    """Run the stages one by one in this (fresh) interpreter; write the timings as JSON."""
    t0 = time.perf_counter()
    from hlc.driver import front_end, gc_paused
    from hlc.passes.reassemble import reassemble
    from hlc.passes.symbolic.to_dae import to_dae
    from hlc.codegen import build_files, find_toolchain, generate as codegen
    from hlc.codegen.build import runtime_library
    t_import = time.perf_counter() - t0
    prof = cProfile.Profile() if profile else None
    if prof:
        prof.enable()
    t = [time.perf_counter()]
    art = front_end(path)
    t.append(time.perf_counter())
    with gc_paused():  # as hlc.driver.plan_model runs the passes
        dae = to_dae(art.flat)
        t.append(time.perf_counter())
        plan, _, _ = reassemble(dae)
    t.append(time.perf_counter())
    files = codegen(plan)
    t.append(time.perf_counter())
    if prof:
        prof.disable()
        s = io.StringIO()
        st = pstats.Stats(prof, stream=s)
        st.sort_stats("tottime").print_stats(25)
        st.sort_stats("cumulative").print_stats(30)
        print(s.getvalue())
        return
    tc = find_toolchain()
    cpu = [_children_cpu()]
    runtime_library(tc)
    t.append(time.perf_counter())
    cpu.append(_children_cpu())
    res = build_files(files, toolchain=tc)
    t.append(time.perf_counter())
    cpu.append(_children_cpu())
    hit = build_files(files, toolchain=tc)
    t.append(time.perf_counter())
    assert not res.cached and hit.cached
    pat = plan.jacobian_pattern
    out.write_text(json.dumps({
        "import": t_import, "front_end": t[1] - t[0], "to_dae": t[2] - t[1],
        "reassemble": t[3] - t[2], "passes": t[3] - t[1], "codegen": t[4] - t[3],
        "runtime_compile": t[5] - t[4], "model_compile": t[6] - t[5], "cache_hit": t[7] - t[6],
        "runtime_compile_cpu": cpu[1] - cpu[0], "model_compile_cpu": cpu[2] - cpu[1],
        "flat_equations": art.balance.equations, "dae_equations": len(dae.equations),
        "states": len(plan.states), "reals": len(plan.reals),
        "jac_nnz": len(pat.rowind) if pat is not None else None,
        "c_files": len(files), "c_bytes": sum(len(v) for v in files.values()),
        "shared": str(res.shared), "exe": str(res.exe), "key": res.key, "dir": str(res.dir),
    }))


def _children_cpu() -> float:
    """CPU seconds (user + system) of the finished child processes (gcc) so far."""
    import resource
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def hlc_build(n: int, path: Path, cache: Path, cap: float, rebuild_cap: float) -> dict:
    env = {**os.environ, "XDG_CACHE_HOME": str(cache)}
    out = cache / f"build{n}.json"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, __file__, "_build", str(path), str(out)], env=env,
                          timeout=cap, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"hlc build of N={n} failed:\n{proc.stdout}\n{proc.stderr}")
    b = json.loads(out.read_text())
    b["cold_wall"] = wall
    b["c_compile"] = b["runtime_compile"] + b["model_compile"]
    b["build_total"] = b["front_end"] + b["passes"] + b["codegen"] + b["c_compile"]
    pipeline = b["front_end"] + b["passes"] + b["codegen"]
    if pipeline <= rebuild_cap:
        t0 = time.perf_counter()
        proc = subprocess.run([str(HLC), "build", str(path), "-o", str(cache / f"chain{n}")],
                              env=env, capture_output=True, text=True, timeout=cap)
        b["rebuild"] = time.perf_counter() - t0
        b["rebuild_measured"] = True
        if proc.returncode != 0 or "cache hit" not in proc.stdout + proc.stderr:
            raise RuntimeError(f"rebuild of N={n} was no cache hit:\n{proc.stdout}{proc.stderr}")
    else:  # the pipeline again plus the cache lookup, not re-run (it is the same work)
        b["rebuild"] = b["import"] + pipeline + b["cache_hit"]
        b["rebuild_measured"] = False
    # the source-level cache (hlc.driver.build_model): a first call records the sources (the
    # pipeline runs, the C build is a hit), then each rebuild in a new process is served
    # without the pipeline; the median of 3 is reported
    rebuild = [sys.executable, "-m", "hlc", "build", str(path), "-o", str(cache / f"chain{n}")]
    proc = subprocess.run(rebuild, env=env, capture_output=True, text=True, timeout=cap)
    if proc.returncode != 0:
        raise RuntimeError(f"build_model of N={n} failed:\n{proc.stdout}{proc.stderr}")
    runs = []
    for _ in range(3):
        t0 = time.perf_counter()
        proc = subprocess.run(rebuild, env=env, capture_output=True, text=True, timeout=cap)
        runs.append(time.perf_counter() - t0)
        if proc.returncode != 0 or "cache hit" not in proc.stdout + proc.stderr:
            raise RuntimeError(f"rebuild of N={n} was no source-cache hit:\n{proc.stdout}"
                               f"{proc.stderr}")
    b["source_rebuild"], b["source_rebuild_runs"] = sorted(runs)[1], runs
    # end to end: `hlc build` cold (a new process, an empty cache: the runtime library
    # compiles while the front end runs)
    cold = cache / "cold"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "hlc", "build", str(path), "-o",
                           str(cache / f"chain{n}-cold")],
                          env={**os.environ, "XDG_CACHE_HOME": str(cold)}, capture_output=True,
                          text=True, timeout=cap)
    b["cold_e2e"] = time.perf_counter() - t0
    if proc.returncode != 0 or "compiled in" not in proc.stdout + proc.stderr:
        raise RuntimeError(f"cold hlc build of N={n} failed:\n{proc.stdout}{proc.stderr}")
    shutil.rmtree(cold, ignore_errors=True)
    return b


def hlc_simulate(n: int, build: dict, args) -> dict:
    from hlc.api import CompiledModel
    from hlc.codegen import BuildResult
    m = CompiledModel(BuildResult(build["key"], Path(build["dir"]), Path(build["exe"]),
                                  Path(build["shared"]), True, 0.0))
    phi, w = generate.state_names(n)
    best, runs = None, []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        r = m.simulate(stop_time=args.stop_time, tolerance=args.tolerance,
                       interval=args.interval, outputs=phi + w,
                       linear_solver=args.linear_solver)
        runs.append(time.perf_counter() - t0)
        if best is None or runs[-1] <= min(runs):
            best = r
    x = np.array([best[k][-1] for k in phi + w])
    st = best.stats
    return {"time": min(runs), "runs": runs, "c_wall": st["wall_seconds"], "x": x,
            "rows": len(best["time"]), "steps": st["steps"], "rhs": st["rhs_evals"],
            "jac": st["jac_evals"], "linsol": st["linear_solver"],
            "etf": st["error_test_fails"], "ncf": st["nonlin_conv_fails"]}


# ---- scipy ------------------------------------------------------------------------------------

class _Timeout(Exception):
    pass


def _alarm(signum, frame):
    raise _Timeout()


def scipy_run(n: int, args) -> dict:
    from scipy.integrate import solve_ivp
    model = reference.NumpyChain(n, generate.PARAMS)
    t_eval = np.linspace(0.0, args.stop_time, round(args.stop_time / args.interval) + 1)
    runs, sol = [], None
    old = signal.signal(signal.SIGALRM, _alarm)
    try:
        for k in range(args.repeats):
            left = args.scipy_cap - sum(runs)
            if k > 0 and runs[-1] > left:
                break  # another run would not fit in the cap: keep the runs done
            signal.setitimer(signal.ITIMER_REAL, max(left, 1.0))
            t0 = time.perf_counter()
            try:
                sol = solve_ivp(model.rhs, (0.0, args.stop_time), np.zeros(2 * n),
                                method="BDF", rtol=args.tolerance,
                                atol=args.atol_factor * args.tolerance,
                                jac=model.jac, t_eval=t_eval)
            except _Timeout:
                return {"time": None, "capped": True, "runs": runs,
                        "cap": args.scipy_cap, "x": None}
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
            runs.append(time.perf_counter() - t0)
    finally:
        signal.signal(signal.SIGALRM, old)
    if not sol.success:
        raise RuntimeError(f"scipy failed for N={n}: {sol.message}")
    return {"time": min(runs), "runs": runs, "capped": False, "x": sol.y[:, -1].copy(),
            "rows": len(sol.t), "rhs": sol.nfev, "jac": sol.njev, "lu": sol.nlu}


# ---- CasADi -----------------------------------------------------------------------------------

def casadi_run(n: int, args, tolerance: float | None = None, repeats: int | None = None) -> dict:
    import casadi as ca
    tol = tolerance or args.tolerance
    grid = np.linspace(0.0, args.stop_time, round(args.stop_time / args.interval) + 1)
    t0 = time.perf_counter()
    dae = reference.casadi_dae(n, generate.PARAMS)
    F = ca.integrator("F", "cvodes", dae, 0.0, grid[1:],
                      {"abstol": args.atol_factor * tol, "reltol": tol,
                       "max_num_steps": 10**8})
    setup = time.perf_counter() - t0
    runs, res = [], None
    for _ in range(repeats or args.repeats):
        t0 = time.perf_counter()
        res = F(x0=np.zeros(2 * n))
        runs.append(time.perf_counter() - t0)
    st = F.stats()
    xf = np.array(res["xf"])
    return {"time": min(runs), "runs": runs, "setup": setup, "x": xf[:, -1].copy(),
            "rows": xf.shape[1] + 1, "steps": st["nsteps"], "rhs": st["nfevals"],
            "jac": st["n_call_jacF"], "lu": st["nlinsetups"]}


NOT_RUN = {"time": None, "runs": [], "setup": None, "x": None, "rows": None, "steps": "—",
           "rhs": "—", "jac": "—", "lu": "—", "capped": False, "not_run": True}


# ---- comparison and table ---------------------------------------------------------------------

def rel_diff(a: np.ndarray | None, b: np.ndarray | None) -> float | None:
    """max over phi and w of  max|a - b| / max|b|  (normwise, per quantity)."""
    if a is None or b is None:
        return None
    n = len(b) // 2
    return max(float(np.max(np.abs(a[s] - b[s])) / max(np.max(np.abs(b[s])), 1e-300))
               for s in (slice(0, n), slice(n, None)))


def fmt(x, spec=".2f", none="—"):
    return none if x is None else format(x, spec)


def table(results: list[dict], args) -> str:
    cols = ["N", "states", "equations (flat / DAE)", "front end", "passes", "codegen",
            "C compile (runtime + model)", "build total",
            "cached rebuild (hlc build / source cache)", "hlc sim",
            "scipy BDF", "CasADi cvodes", "scipy / hlc", "CasADi / hlc",
            "max rel. diff (hlc-scipy, hlc-CasADi, scipy-CasADi)", "vs tight ref (hlc, scipy, CasADi)"]
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for r in results:
        b, h, s, c = r["build"], r["hlc"], r["scipy"], r["casadi"]
        sc = ("not run" if s.get("not_run") else f"> {s['cap']:.0f} (capped)" if s.get("capped")
              else fmt(s["time"], ".3f")
              + ("" if len(s["runs"]) >= args.repeats else f" ({len(s['runs'])} run)"))
        ref = r.get("ref")
        lines.append("| " + " | ".join([
            str(r["n"]), str(b["states"]), f"{b['flat_equations']} / {b['dae_equations']}",
            fmt(b["front_end"]), fmt(b["passes"]), fmt(b["codegen"]),
            f"{b['c_compile']:.1f} ({b['runtime_compile']:.1f} + {b['model_compile']:.1f})",
            fmt(b["build_total"], ".1f"),
            fmt(b["rebuild"], ".1f") + ("" if b["rebuild_measured"] else " (est.)")
            + f" / {b['source_rebuild']:.2f}",
            fmt(h["time"], ".3f"), sc, fmt(c["time"], ".3f", "not run"),
            fmt(s["time"] / h["time"] if s["time"] else None, ".0f", "—") + ("x" if s["time"] else ""),
            fmt(c["time"] / h["time"] if c["time"] else None, ".1f", "—") + ("x" if c["time"] else ""),
            ", ".join(fmt(r["diff"][k], ".1e") for k in ("hlc-scipy", "hlc-casadi",
                                                         "scipy-casadi")),
            ", ".join(fmt(ref[k], ".1e") for k in ("hlc", "scipy", "casadi")) if ref else "—",
        ]) + " |")
    return "\n".join(lines)


def stats_table(results: list[dict]) -> str:
    lines = ["| N | solver | steps | rhs evals | Jacobian evals | LU / lin. setups | "
             "linear solver | runs (s) |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        h, s, c = r["hlc"], r["scipy"], r["casadi"]
        runs = lambda d: ", ".join(f"{x:.3f}" for x in d["runs"]) or "—"  # noqa: E731
        lines.append(f"| {r['n']} | hlc (CVODE) | {h['steps']} | {h['rhs']} | {h['jac']} | — | "
                     f"{h['linsol']} | {runs(h)} |")
        lines.append(f"| {r['n']} | scipy BDF | — | {s.get('rhs', '—')} | {s.get('jac', '—')} | "
                     f"{s.get('lu', '—')} | SuperLU (splu) | {runs(s)} |")
        lines.append(f"| {r['n']} | CasADi cvodes | {c['steps']} | {c['rhs']} | {c['jac']} | "
                     f"{c['lu']} | csparse | {runs(c)} (setup {fmt(c['setup'])}) |")
    return "\n".join(lines)


def verdicts(results: list[dict]) -> str:
    out = []
    for r in results:
        h, s, c = r["hlc"], r["scipy"], r["casadi"]
        if s.get("not_run"):
            pass
        elif s["time"]:
            ratio = s["time"] / h["time"]
            out.append(f"N={r['n']}: hlc vs scipy {ratio:.0f}x "
                       f"({'met' if ratio >= GOAL_SCIPY_RATIO else 'NOT met'}, goal >= 30x)")
        else:
            out.append(f"N={r['n']}: hlc vs scipy > {s['cap'] / h['time']:.0f}x (scipy capped)")
        if c["time"]:
            ratio = c["time"] / h["time"]
            out.append(f"N={r['n']}: hlc vs CasADi {ratio:.2f}x "
                       f"({'met' if ratio >= 1.0 else 'NOT met'}, goal: hlc no slower)")
        if r["n"] == GOAL_BUILD_N:
            # what a user waits for: `build_model` into an empty cache, the runtime library
            # compiling beside the front end (the staged "build total" runs them in sequence)
            bt = r["build"]["cold_e2e"]
            out.append(f"N={r['n']}: build {bt:.1f} s cold end to end "
                       f"({'met' if bt < GOAL_BUILD_SECONDS else 'NOT met'}, goal < 15 s)")
    return "\n".join(out)


def machine() -> str:
    cpu = "?"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import casadi
    import scipy
    cc = subprocess.run(["gcc", "--version"], capture_output=True, text=True).stdout
    rev = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                         capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "-C", str(ROOT), "status", "--porcelain", "hlc", "runtime"],
                           capture_output=True, text=True).stdout.strip()
    sundials = json.loads((ROOT / ".venv" / "sundials.json").read_text()).get("version", "?") \
        if (ROOT / ".venv" / "sundials.json").is_file() else "?"
    return (f"{os.cpu_count()} cores, {cpu}; {platform.platform()}; Python "
            f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}, "
            f"casadi {casadi.__version__}; {cc.splitlines()[0] if cc else 'gcc ?'}; SUNDIALS "
            f"{sundials}; hlc at {rev}{' + uncommitted changes in hlc/ or runtime/' if dirty else ''}")


# ---- main -------------------------------------------------------------------------------------

def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv[:1] == ["_build"]:
        build_child(Path(argv[1]), Path(argv[2]))
        return 0
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=list(SIZES))
    ap.add_argument("--repeats", type=int, default=3, help="simulation runs, best reported")
    ap.add_argument("--stop-time", type=float, default=1.0)
    ap.add_argument("--tolerance", type=float, default=1e-6)
    ap.add_argument("--atol-factor", type=float, default=0.1,
                    help="scipy's and CasADi's atol = this x --tolerance (hlc's runtime: 0.1)")
    ap.add_argument("--interval", type=float, default=1e-3)
    ap.add_argument("--linear-solver", default="auto", choices=["auto", "dense", "klu", "band"],
                    help="hlc's linear solver (auto: KLU below 1,000 states, band above)")
    ap.add_argument("--scipy-cap", type=float, default=600.0,
                    help="seconds of scipy per N (all its runs together)")
    ap.add_argument("--build-cap", type=float, default=3600.0, help="seconds for one hlc build")
    ap.add_argument("--rebuild-cap", type=float, default=300.0,
                    help="measure the cached rebuild only if the pipeline took at most this")
    ap.add_argument("--ref-max", type=int, default=1000,
                    help="largest N checked against a tight (1e-10) CasADi reference")
    ap.add_argument("--solvers", default="hlc,casadi,scipy",
                    help="comma list of the comparison solvers to run besides hlc "
                    "(casadi, scipy); the others are shown as not run")
    ap.add_argument("--casadi-repeats", type=int, help="CasADi runs (default: --repeats)")
    ap.add_argument("--json", type=Path, help="also write the raw results here")
    ap.add_argument("--keep", type=Path, help="folder for the models and the build cache")
    ap.add_argument("--build-only", action="store_true",
                    help="only the hlc build stages (no simulation, no tables)")
    ap.add_argument("--profile-build", type=int, metavar="N",
                    help="only cProfile hlc's front end + passes + codegen for this N")
    args = ap.parse_args(argv)

    work = args.keep or Path(tempfile.mkdtemp(prefix="hlc-chain-"))
    work.mkdir(parents=True, exist_ok=True)
    if args.profile_build:
        path = generate.write(args.profile_build, work / f"chain{args.profile_build}.hlm")
        subprocess.run([sys.executable, "-c",
                        "import sys; sys.path[:0] = [%r, %r]; import run; "
                        "run.build_child(__import__('pathlib').Path(%r), None, profile=True)"
                        % (str(ROOT), str(HERE), str(path))], check=True)
        return 0

    print(f"# machine: {machine()}", flush=True)
    results = []
    for n in args.sizes:
        cache = work / f"cache{n}"
        shutil.rmtree(cache, ignore_errors=True)
        cache.mkdir(parents=True)
        path = generate.write(n, work / f"chain{n}.hlm")
        print(f"## N={n}: hlc build ...", flush=True)
        b = hlc_build(n, path, cache, args.build_cap, args.rebuild_cap)
        print(f"   front {b['front_end']:.2f} passes {b['passes']:.2f} (to_dae {b['to_dae']:.2f}"
              f", reassemble {b['reassemble']:.2f}) codegen {b['codegen']:.2f} C "
              f"{b['runtime_compile']:.1f}+{b['model_compile']:.1f} (gcc CPU "
              f"{b['runtime_compile_cpu']:.1f}+{b['model_compile_cpu']:.1f}) rebuild {b['rebuild']:.1f}"
              f" source-cache rebuild {b['source_rebuild']:.2f} {b['source_rebuild_runs']}"
              f" cold end-to-end {b['cold_e2e']:.1f}"
              f" | states {b['states']} eqs {b['flat_equations']}/{b['dae_equations']} "
              f"C {b['c_bytes'] / 1e6:.1f} MB in {b['c_files']} files", flush=True)
        if args.build_only:
            continue
        h = hlc_simulate(n, b, args)
        print(f"   hlc sim {h['time']:.3f} s (runs {h['runs']}), steps {h['steps']} "
              f"rhs {h['rhs']} jac {h['jac']} {h['linsol']}", flush=True)
        solvers = args.solvers.split(",")
        c = casadi_run(n, args, repeats=args.casadi_repeats) if "casadi" in solvers else NOT_RUN
        print(f"   casadi {fmt(c['time'], '.3f', 'not run')} s (setup {fmt(c['setup'])}), "
              f"steps {c['steps']} rhs {c['rhs']} jac {c['jac']}", flush=True)
        s = scipy_run(n, args) if "scipy" in solvers else NOT_RUN
        print(f"   scipy {fmt(s['time'], '.3f', 'not run' if s.get('not_run') else 'capped')} s"
              f" (runs {s['runs']}), "
              f"rhs {s.get('rhs')} jac {s.get('jac')} lu {s.get('lu')}", flush=True)
        diff = {"hlc-scipy": rel_diff(h["x"], s["x"]), "hlc-casadi": rel_diff(h["x"], c["x"]),
                "scipy-casadi": rel_diff(s["x"], c["x"])}
        ref = None
        if n <= args.ref_max and "casadi" in solvers:
            tight = casadi_run(n, args, tolerance=1e-10, repeats=1)
            ref = {"hlc": rel_diff(h["x"], tight["x"]), "scipy": rel_diff(s["x"], tight["x"]),
                   "casadi": rel_diff(c["x"], tight["x"])}
        print(f"   max rel diff {diff}; vs 1e-10 reference {ref}", flush=True)
        results.append({"n": n, "build": b, "hlc": h, "scipy": s, "casadi": c, "diff": diff,
                        "ref": ref})
    print()
    print(table(results, args))
    print()
    print(stats_table(results))
    print()
    print(verdicts(results))
    if args.json:
        def clean(o):
            if isinstance(o, np.ndarray):
                return o.tolist()  # final states
            if isinstance(o, dict):
                return {k: clean(v) for k, v in o.items()}
            return o
        args.json.write_text(json.dumps({"machine": machine(), "args": vars(args) | {
            "json": str(args.json), "keep": str(args.keep)},
            "results": [clean(r) for r in results]}, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
