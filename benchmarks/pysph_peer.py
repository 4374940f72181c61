"""Run PySPH 1.0b2's Taylor-Green example (and the peers' dam break) as a peer for the sphcouple benchmarks.

PySPH lives in its own virtual environment (it needs its own numpy/Cython and
compiles its kernels with gcc at run time), so it is always run in a
subprocess with that environment's interpreter.  This module imports only the
standard library; it can be imported from the project's interpreter and be
used as a script by either interpreter.

What is run (the stock example, configured from its command line only)::

    OMP_NUM_THREADS=<threads> <python> -m pysph.examples.taylor_green \\
        --scheme wcsph --kernel WendlandQuintic --hdx 1.3 --nx 316 --re 100 \\
        --delta-sph --max-steps 200 --disable-output --openmp -d <tmp>/out

* 2-D periodic unit box, U = 1, c0 = 10 (the example's constants), Re = 100
  (nu = 0.01 -> ``LaminarViscosityDeltaSPH``), Tait EOS gamma = 7, PEC
  integrator (one rate evaluation per step), XSPH, no artificial viscosity
  (alpha = 0 in the example).
* ``--kernel WendlandQuintic`` is PySPH's Wendland C2 kernel (support 2h); the
  example's own default is ``QuinticSpline`` with hdx = 1.0 (support 3h), which
  would not be the same scene as ours.
* ``--delta-sph`` is PySPH's density diffusion (Marrone et al. 2011 delta-SPH,
  with a renormalised density gradient: two extra neighbour passes per step).
  ``density_diffusion=False`` drops it (plain continuity + laminar viscosity).
* ``--openmp`` is passed at every thread count, also at 1 thread, as in
  /work/shared/peers/README.md; OMP_NUM_THREADS sets the thread count.
  (In 1.0b2 ``--openmp`` comes from compyle's ArgumentParser; it is honoured.)

Timing (same rule as the peers' dam-break figures): stepping time =
PySPH's "Run took" minus ``Integrator.initial_acceleration`` from
``OUT/profile_info.csv`` (the initial rate evaluation and neighbour build at
t = 0).  PySPH's set-up, including the 10-60 s Cython/gcc compile of the
generated kernels on the first run of a configuration, is outside "Run took";
``warmup=True`` additionally runs a tiny ``--nx 20 --max-steps 1`` case first
so that the compiled module (cached in ~/.pysph, independent of nx) exists
before the timed run.

particle_steps_per_second = nx**2 (real fluid particles, periodic ghosts not
counted) * steps / seconds.

``run_pysph_dam_break(dx, steps, threads)`` runs the peers' dam break
(/work/shared/peers/pysph_dam_break_2d_fixed.py: the stock dam_break_2d with
h and m following --dx) with the same timing rule; its particle-steps/s count
fluid + boundary particles, as the peers' figures do.  bench_dam_break.py
runs it side by side with ours.
"""
from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

PYSPH_VERSION = "1.0b2"
DEFAULT_VENV = "/opt/pysph-venv"
DEFAULT_VENV_PYTHON = DEFAULT_VENV + "/bin/python"
ENV_VAR = "SPHCOUPLE_PYSPH_PYTHON"
EXAMPLE_MODULE = "pysph.examples.taylor_green"
DEFAULT_KERNEL = "WendlandQuintic"   # Wendland C2, support 2h
KERNEL_SUPPORT = {"WendlandQuintic": 2.0, "CubicSpline": 2.0, "Gaussian": 3.0,
                  "QuinticSpline": 3.0, "WendlandQuinticC4": 2.0,
                  "WendlandQuinticC6": 2.0}

INSTALL_HINT = (
    "python3.11 -m venv {venv} && {venv}/bin/pip install pysph=={ver}  "
    "(needs gcc/g++ and Python headers; then run any example once to compile; "
    "or point {env} at an interpreter that has pysph)  "
    "-- see benchmarks/README.md"
).format(venv=DEFAULT_VENV, ver=PYSPH_VERSION, env=ENV_VAR)


class PySPHNotAvailable(RuntimeError):
    """No interpreter with an importable PySPH was found."""


class PySPHRunError(RuntimeError):
    """PySPH ran but failed, or its timing could not be parsed."""


# --------------------------------------------------------------------------
# Finding the interpreter
# --------------------------------------------------------------------------
_CHECK_SRC = ("import pysph, " + EXAMPLE_MODULE + "; "
              "print(getattr(pysph, '__version__', '?'))")
_version_cache: dict[str, str | None] = {}


def child_env(threads: int | None = None) -> dict:
    """The environment of a PySPH subprocess: this one without the project's
    PYTHONPATH/PYTHONHOME, with OMP_NUM_THREADS = ``threads`` if given."""
    env = dict(os.environ)
    # The project's PYTHONPATH/PYTHONHOME (numpy, numba, ...) must not leak
    # into PySPH's own environment.
    env.pop("PYTHONPATH", None)
    env.pop("PYTHONHOME", None)
    if threads is not None:
        env["OMP_NUM_THREADS"] = str(int(threads))
    return env


def pysph_version(python: str) -> str | None:
    """PySPH version importable by ``python`` (None if it cannot import it)."""
    if python in _version_cache:
        return _version_cache[python]
    version = None
    if python and (os.path.exists(python) or os.path.sep not in python):
        try:
            res = subprocess.run([python, "-c", _CHECK_SRC], env=child_env(),
                                 capture_output=True, text=True, timeout=300)
            if res.returncode == 0:
                version = res.stdout.strip().splitlines()[-1]
        except (OSError, subprocess.TimeoutExpired):
            version = None
    _version_cache[python] = version
    return version


def pysph_available(python: str | None = None) -> str | None:
    """Interpreter path that can import PySPH, or None.

    Order: the ``python`` argument, else $SPHCOUPLE_PYSPH_PYTHON (an explicit
    choice: no fallback if it lacks PySPH), else /opt/pysph-venv/bin/python if
    it exists, else ``sys.executable`` if PySPH imports there.
    """
    explicit = python or os.environ.get(ENV_VAR)
    if explicit:
        return explicit if pysph_version(explicit) else None
    candidates = []
    if os.path.exists(DEFAULT_VENV_PYTHON):
        candidates.append(DEFAULT_VENV_PYTHON)
    candidates.append(sys.executable)
    for cand in candidates:
        if pysph_version(cand):
            return cand
    return None


def not_available_message() -> str:
    return "PySPH not available: " + INSTALL_HINT


# --------------------------------------------------------------------------
# Scene helpers
# --------------------------------------------------------------------------
def lattice_neighbours(hdx: float, support: float = 2.0) -> int:
    """Neighbours (self included) of a particle on a square 2-D lattice that
    lie strictly inside the kernel support radius support*h = support*hdx*dx
    (the kernel vanishes on the support radius itself)."""
    r = support * hdx
    n = int(math.floor(r))
    return sum(1 for i in range(-n, n + 1) for j in range(-n, n + 1)
               if i * i + j * j < r * r - 1e-12)


def build_command(python: str, nx: int, steps: int, outdir: str,
                  hdx: float = 1.3, kernel: str = DEFAULT_KERNEL,
                  density_diffusion: bool = True, openmp: bool = True,
                  re_number: float = 100.0, extra_args=()) -> list[str]:
    cmd = [python, "-m", EXAMPLE_MODULE,
           "--scheme", "wcsph", "--kernel", kernel, "--hdx", repr(float(hdx)),
           "--nx", str(int(nx)), "--re", repr(float(re_number)),
           "--max-steps", str(int(steps)), "--disable-output"]
    if density_diffusion:
        cmd.append("--delta-sph")
    if openmp:
        cmd.append("--openmp")
    cmd += ["-d", outdir]
    cmd += [str(a) for a in extra_args]
    return cmd


_RUN_TOOK = re.compile(r"Run took:\s*([0-9.eE+-]+)\s*secs")
_SETUP_TOOK = re.compile(r"Setup took:\s*([0-9.eE+-]+)\s*secs")
_NFLUID = re.compile(r"nfluid\s*=\s*(\d+)")
_NTOTAL = re.compile(r"^\s*fluid:\s*(\d+)\s*$", re.M)


def _read_profile(path: Path) -> dict[str, tuple[int, float]]:
    prof = {}
    with open(path, newline="") as fh:
        for row in csv.DictReader(fh):
            prof[row["function"]] = (int(row["calls"]), float(row["time"]))
    return prof


def _tail(text: str, n: int = 3000) -> str:
    return text[-n:]


def _cpu_ticks() -> tuple[float, float] | None:
    """(busy, steal) CPU seconds summed over all CPUs, from /proc/stat."""
    try:
        with open("/proc/stat") as fh:
            f = [float(v) for v in fh.readline().split()[1:]]
        hz = os.sysconf("SC_CLK_TCK")
    except (OSError, ValueError, IndexError):
        return None
    # user nice system idle iowait irq softirq steal ...
    busy = f[0] + f[1] + f[2] + f[5] + f[6]
    steal = f[7] if len(f) > 7 else 0.0
    return busy / hz, steal / hz


def _children_cpu() -> float:
    try:
        import resource
        ru = resource.getrusage(resource.RUSAGE_CHILDREN)
        return ru.ru_utime + ru.ru_stime
    except (ImportError, OSError):
        return 0.0


def with_host_load(run, *args, **kwargs):
    """``run(*args, **kwargs)`` (which runs child processes) and the host's
    load while it ran: ``(result, {"wall", "cpu_cores_used",
    "other_load_cores", "steal_cores"})``, in cores (Linux /proc/stat; None
    where it cannot be read)."""
    import time
    t0, c0, k0 = time.monotonic(), _children_cpu(), _cpu_ticks()
    result = run(*args, **kwargs)
    wall = time.monotonic() - t0
    own_cpu = _children_cpu() - c0
    k1 = _cpu_ticks()
    other = steal = None
    if k0 and k1 and wall > 0:
        # CPU used by everything else on the host while the child ran, in
        # cores (a contended machine makes the figure meaningless).
        other = max(0.0, (k1[0] - k0[0]) - own_cpu) / wall
        steal = (k1[1] - k0[1]) / wall
    return result, {"wall": wall,
                    "cpu_cores_used": own_cpu / wall if wall > 0 else None,
                    "other_load_cores": other, "steal_cores": steal}


def _run_once(cmd: list[str], threads: int, cwd: str, outdir: str,
              timeout: float | None) -> dict:
    try:
        res, load = with_host_load(subprocess.run, cmd, cwd=cwd,
                                   env=child_env(threads),
                                   capture_output=True, text=True,
                                   timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        raise PySPHRunError(f"PySPH timed out after {timeout} s: "
                            f"{' '.join(cmd)}") from exc
    out = (res.stdout or "") + "\n" + (res.stderr or "")
    if res.returncode != 0:
        raise PySPHRunError(f"PySPH exited with {res.returncode}: "
                            f"{' '.join(cmd)}\n{_tail(out)}")
    m_run = _RUN_TOOK.search(out)
    if not m_run:
        raise PySPHRunError("could not find 'Run took: ... secs' in PySPH "
                            f"output of {' '.join(cmd)}\n{_tail(out)}")
    prof_path = Path(outdir) / "profile_info.csv"
    if not prof_path.exists():
        raise PySPHRunError(f"PySPH wrote no {prof_path}\n{_tail(out)}")
    try:
        prof = _read_profile(prof_path)
        init_acc = prof["Integrator.initial_acceleration"][1]
    except (KeyError, ValueError) as exc:
        raise PySPHRunError(f"no Integrator.initial_acceleration in "
                            f"{prof_path}: {exc}") from exc
    m_nf = _NFLUID.search(out)
    m_nt = _NTOTAL.search(out)
    m_setup = _SETUP_TOOK.search(out)
    steps_done = prof.get("Integrator.stage1", (None, 0.0))[0]
    return {
        "run_took": float(m_run.group(1)),
        "initial_acceleration": init_acc,
        "setup_took": float(m_setup.group(1)) if m_setup else None,
        "nfluid": int(m_nf.group(1)) if m_nf else None,
        "n_with_ghosts": int(m_nt.group(1)) if m_nt else None,
        "steps_done": steps_done,
        **load,
        "output": out,
    }


# --------------------------------------------------------------------------
# Public API
# --------------------------------------------------------------------------
def _timed_run(build, threads: int, python, workdir, warmup: bool,
               timeout, prefix: str) -> tuple[dict, dict]:
    """Run one PySPH case in a subprocess and time its stepping.

    ``build(py, outdir, warm)`` returns the command line; with ``warmup`` a
    tiny case (``warm=True``: the same equations, so the same generated
    module) runs first, so that nothing is compiled in the timed run.
    Returns (the result fields every case shares, the parsed run).
    """
    py = pysph_available(python)
    if py is None:
        raise PySPHNotAvailable(not_available_message())
    version = pysph_version(py) or "?"
    tmp = None
    if workdir is None:
        tmp = tempfile.TemporaryDirectory(prefix=prefix)
        workdir = tmp.name
    workdir = str(workdir)
    os.makedirs(workdir, exist_ok=True)
    try:
        warm = None
        if warmup:
            wout = tempfile.mkdtemp(prefix="warmup_", dir=workdir)
            warm = _run_once(build(py, wout, True), threads, workdir, wout,
                             timeout)
        out = tempfile.mkdtemp(prefix="out_", dir=workdir)
        cmd = build(py, out, False)
        r = _run_once(cmd, threads, workdir, out, timeout)
    finally:
        if tmp is not None:
            tmp.cleanup()
    seconds = r["run_took"] - r["initial_acceleration"]
    if not seconds > 0:
        raise PySPHRunError(f"non-positive stepping time {seconds} from {r}")
    shown = ["OMP_NUM_THREADS=%d" % int(threads)] + cmd
    shown[shown.index(out)] = "OUT"
    return {
        "code": "PySPH " + version,
        "seconds": seconds,
        "threads": int(threads),
        "command": " ".join(shown),
        "run_took": r["run_took"],
        "initial_acceleration": r["initial_acceleration"],
        "setup_seconds": r["setup_took"],
        # Host load while it ran (Linux /proc/stat): cores used by PySPH,
        # by other processes, and stolen by the hypervisor.
        "cpu_cores_used": r["cpu_cores_used"],
        "other_load_cores": r["other_load_cores"],
        "steal_cores": r["steal_cores"],
        "warmup_setup_seconds": warm["setup_took"] if warm else None,
        "python": py,
    }, r


def run_pysph_taylor_green(nx: int, steps: int, threads: int,
                           hdx: float = 1.3, python: str | None = None,
                           workdir=None, *, kernel: str = DEFAULT_KERNEL,
                           density_diffusion: bool = True,
                           openmp: bool = True, warmup: bool = True,
                           timeout: float | None = None,
                           extra_args=()) -> dict:
    """Run PySPH's Taylor-Green example once and time its stepping.

    Returns ``{"code", "particles", "steps", "seconds", "particle_steps_per_second",
    "kernel", "hdx", "threads", "command", ...}`` where ``seconds`` is the
    stepping time only ("Run took" - Integrator.initial_acceleration).
    Raises PySPHNotAvailable if no interpreter has PySPH, PySPHRunError if the
    run fails or its timing cannot be parsed.
    """
    common = dict(hdx=hdx, kernel=kernel, density_diffusion=density_diffusion,
                  openmp=openmp, extra_args=extra_args)

    def build(py, out, warm):
        return build_command(py, 20 if warm else nx, 1 if warm else steps,
                             out, **common)

    base, r = _timed_run(build, threads, python, workdir, warmup, timeout,
                         "pysph_tg_")
    particles = r["nfluid"] if r["nfluid"] is not None else int(nx) ** 2
    steps_done = r["steps_done"] if r["steps_done"] else int(steps)
    support = KERNEL_SUPPORT.get(kernel)
    return {
        "code": base["code"],
        "particles": particles,
        "steps": steps_done,
        "seconds": base["seconds"],
        "particle_steps_per_second": particles * steps_done / base["seconds"],
        "kernel": kernel + (f" (support {support:g}h)" if support else ""),
        "hdx": float(hdx),
        # extra detail
        "neighbours": (lattice_neighbours(hdx, support) if support else None),
        "density_diffusion": ("delta-SPH (Marrone 2011)" if density_diffusion
                              else None),
        "openmp": bool(openmp),
        "particles_with_ghosts": r["n_with_ghosts"],
        **base,
    }


# The peers' dam break: PySPH's dam_break_2d with h and m following --dx
# (/work/shared/peers/pysph_dam_break_2d_fixed.py; $SPHCOUPLE_PYSPH_DAM_BREAK
# names another copy).
DAM_BREAK_ENV = "SPHCOUPLE_PYSPH_DAM_BREAK"
DAM_BREAK_SCRIPT = (Path(__file__).resolve().parents[2] / "shared" / "peers"
                    / "pysph_dam_break_2d_fixed.py")
_NDAM = re.compile(r"n_fluid\s*=\s*(\d+)\s+n_boundary\s*=\s*(\d+)")


def dam_break_script() -> Path | None:
    """The fixed dam-break script, or None if it is not there."""
    path = Path(os.environ.get(DAM_BREAK_ENV) or DAM_BREAK_SCRIPT)
    return path if path.exists() else None


def require_dam_break_script(script=None) -> Path:
    """``script`` (default: `dam_break_script`) as a Path; PySPHNotAvailable
    if it is not there."""
    script = script or dam_break_script()
    if script is None or not Path(script).exists():
        raise PySPHNotAvailable(f"PySPH's dam break script not found "
                                f"({DAM_BREAK_SCRIPT} or ${DAM_BREAK_ENV})")
    return Path(script)


def dam_break_dx(n_fluid: int) -> float:
    """PySPH's --dx for about ``n_fluid`` fluid particles (its 1 x 2 m column
    holds 2/dx^2): 0.0141, 0.00705, 0.003525 at 10k, 40k, 160k, as in the
    peers' README."""
    return 0.0141 * math.sqrt(1e4 / n_fluid)


def build_dam_break_command(python: str, script, dx: float, steps: int,
                            outdir: str, openmp: bool = True) -> list[str]:
    cmd = [python, str(script), "--dx", repr(float(dx)),
           "--max-steps", str(int(steps)), "--disable-output"]
    if openmp:
        cmd.append("--openmp")
    return cmd + ["-d", outdir]


def run_pysph_dam_break(dx: float, steps: int, threads: int,
                        python: str | None = None, workdir=None, *,
                        script=None, openmp: bool = True, warmup: bool = True,
                        timeout: float | None = None) -> dict:
    """Run the peers' PySPH dam break (WCSPH, WendlandQuintic, hdx 1.3, PEC,
    artificial viscosity alpha 0.1, 4 layers of boundary particles) once and
    time its stepping, the same rule as Taylor-Green.  ``particles`` =
    fluid + boundary (as the peers' figures count them); also ``fluid``,
    ``boundary`` and ``fluid_steps_per_second``.  The warm-up is the stock
    dx = 0.03 for one step (same generated module)."""
    script = require_dam_break_script(script)

    def build(py, out, warm):
        return build_dam_break_command(py, script, 0.03 if warm else dx,
                                       1 if warm else steps, out, openmp)

    base, r = _timed_run(build, threads, python, workdir, warmup, timeout,
                         "pysph_db_")
    m = _NDAM.search(r["output"])
    if not m:
        raise PySPHRunError("no 'n_fluid = ... n_boundary = ...' line in the "
                            f"output of {base['command']}")
    fluid, boundary = int(m.group(1)), int(m.group(2))
    steps_done = r["steps_done"] if r["steps_done"] else int(steps)
    seconds = base["seconds"]
    return {
        "code": base["code"],
        "particles": fluid + boundary,
        "fluid": fluid,
        "boundary": boundary,
        "steps": steps_done,
        "seconds": seconds,
        "particle_steps_per_second": (fluid + boundary) * steps_done / seconds,
        "fluid_steps_per_second": fluid * steps_done / seconds,
        "dx": float(dx),
        "kernel": "WendlandQuintic (support 2h)",
        "hdx": 1.3,
        # on the initial square lattice, interior (PySPH reports none)
        "neighbours": lattice_neighbours(1.3, 2.0),
        **base,
    }


def median_run(runs: list[dict]) -> dict:
    """One result for several runs of the same case: the median stepping
    time, the rates from it, and every run's timing under ``all_*``."""
    secs = [r["seconds"] for r in runs]
    med = statistics.median(secs)
    result = dict(runs[0])
    for key in ("particle_steps_per_second", "fluid_steps_per_second"):
        if key in result:
            result[key] *= runs[0]["seconds"] / med
    for key in ("run_took", "initial_acceleration", "setup_seconds",
                "cpu_cores_used", "other_load_cores", "steal_cores"):
        result.pop(key, None)
    result.update(seconds=med, repeats=len(runs), all_seconds=secs,
                  all_run_took=[r["run_took"] for r in runs],
                  all_initial_acceleration=[r["initial_acceleration"]
                                            for r in runs],
                  all_other_load_cores=[r["other_load_cores"] for r in runs],
                  all_steal_cores=[r["steal_cores"] for r in runs])
    return result


def run_pysph_median(nx: int, steps: int, threads: int, repeats: int = 3,
                     **kw) -> dict:
    """Median over ``repeats`` Taylor-Green runs (warm-up only before the
    first)."""
    later = dict(kw, warmup=False)
    return median_run([run_pysph_taylor_green(nx, steps, threads,
                                              **(later if i else kw))
                       for i in range(int(repeats))])


def run_or_skip(nx: int, steps: int, threads: int, **kw) -> dict | None:
    """For the side-by-side benchmark: the result dict, or None after printing
    'PySPH not available: <how to install>'."""
    try:
        return run_pysph_median(nx, steps, threads, **kw)
    except PySPHNotAvailable as exc:
        print(str(exc))
        return None


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--nx", type=int, default=316)
    p.add_argument("--steps", type=int, default=200)
    p.add_argument("--threads", type=int, nargs="+", default=[1])
    p.add_argument("--repeats", type=int, default=1)
    p.add_argument("--hdx", type=float, default=1.3)
    p.add_argument("--kernel", default=DEFAULT_KERNEL)
    p.add_argument("--python", default=None,
                   help=f"interpreter with PySPH (default: ${ENV_VAR}, "
                        f"{DEFAULT_VENV_PYTHON}, this one)")
    p.add_argument("--no-density-diffusion", action="store_true",
                   help="drop --delta-sph")
    p.add_argument("--no-warmup", action="store_true")
    p.add_argument("--workdir", default=None)
    args = p.parse_args(argv)
    if pysph_available(args.python) is None:
        print(not_available_message())
        return 0
    for t in args.threads:
        res = run_pysph_median(
            args.nx, args.steps, t, repeats=args.repeats, hdx=args.hdx,
            python=args.python, workdir=args.workdir, kernel=args.kernel,
            density_diffusion=not args.no_density_diffusion,
            warmup=not args.no_warmup)
        print(json.dumps(res, indent=1), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
