"""Python-side benchmark of HertzWheel.fmu (issue 6): wall and CPU time at matched accuracy.

One 10 s scenario, integrated every way, all in one run of this script:

1. HertzWheel.fmu under fmpy: an `FMU2Slave` loop with fmpy's high-level calls (the plain way),
   and the same loop calling fmpy's ctypes functions with preallocated buffers ("lean");
2. HertzWheelPy, the same equations as a PythonFMU FMU (`examples/pythonfmu_wheel.py`, built
   here with pythonfmu into a temporary directory), under the same fmpy loop, with either of
   its integrators: scipy `solve_ivp(DOP853)` per communication step, or a hand-written
   scalar Dormand-Prince 5(4);
3. scipy `solve_ivp` on the same equations, DOP853 and LSODA: restarted at every input sample
   (the rail's slope changes there) and, for contrast, in one call over the 10 s.

Usage (after `make fmu`; 2-4 minutes on this machine, depending on its load; `--quick` about 1):

    .venv/bin/python examples/bench_python.py [--fmu target/fmu/HertzWheel.fmu] [--out out/bench] [--quick]

Scenario: the realistic preset (m = 800 kg, F_preload = 75 kN, stiffness_model = 3 elliptic
Hertz, d_w = 0.92 m, R_w_profile = INF, R_r_head = 0.3 m: z* = 90 um, f0 = 200 Hz) on an FRA
class-5 track (MODEL.md section 5, from the project's `hertzwheel_tracks` package: wavelengths
0.2-100 m, 2000 cosines, seed 1, repeat length about 400 m > the 278 m run) at 100 km/h for 10 s,
1 ms communication steps.
The rail input is the piecewise-linear interpolant of the track sampled every 1 ms: before
each step the master sets `r = r(t_n)` and the slope `(r(t_n+1) - r(t_n)) / h` (HertzWheel:
`fmi2SetRealInputDerivatives`, order 1; HertzWheelPy: its input `r_rate`; scipy: the same
formula in the right-hand side). Why this case and this interpolation: it is the realistic
load case of issue 6; the wheel keeps contact all the time (HertzWheel's `contact_losses`
stays 0, checked below), so integrators without event location are not at a disadvantage;
and a continuous rail is physics, whereas with the rail held over each step the staircase's
~70 um jumps (comparable with z*) excite the wheel artificially and make it lose contact.

Accuracy: `max |x(t_n) - x_ref(t_n)| / z*` over the 10001 communication points, against a
reference from scipy DOP853 at rtol = 1e-13 (tighter than the 1e-12 of the issue; atol
negligible), restarted at every sample, i.e. on exactly the same piecewise-defined equations.
HertzWheel at tolerance 1e-13 is printed against it as a check of the reference.

Cost: wall time (`time.perf_counter`) and CPU time (`time.process_time`) of the 10 s run
(the loop only for the FMUs: instantiation and initialization are not counted). The machine
may be shared with other jobs, so the ratios use CPU time; wall time is printed beside it.
HertzWheel runs are repeated 3 times (median), the others once.

Matched accuracy: HertzWheel at its default tolerance 1e-8 has error E. Every other method
runs a tolerance sweep; its cost at error E is interpolated (log-log) between the two runs that
bracket E on its work-precision front (runs that another run beats on both error and cost are
dropped). Should a method never reach E, its most accurate run is used and the ratio is marked
">=" (HertzWheel is then the more accurate of the two). Targets: HertzWheel >= 20x faster than
the PythonFMU equivalent and >= 10x faster than solve_ivp at equal or better accuracy; each is
judged against the fastest variant of its kind (the better of HertzWheelPy's two integrators;
the fastest way of calling solve_ivp).

Outputs: the tables on stdout, `work_precision.png` (error vs CPU time) and
`bench_python.json` (every run) in `--out`.
"""

import argparse
import ctypes
import gc
import json
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent

SPEED = 100 / 3.6  # m/s
H = 1e-3  # communication step, s
REALISTIC = {"m": 800.0, "F_preload": 75e3, "d_w": 0.92, "R_w_profile": float("inf"), "R_r_head": 0.3}
TARGET_PYTHONFMU = 20.0
TARGET_SOLVE_IVP = 10.0


# --------------------------------------------------------------------------------------------
# The rail


def rail_samples(duration, h, seed=1):
    """r(t_n), t_n = n h, n = 0..N: FRA class 5 at 100 km/h, wavelengths 0.2-100 m, 2000 cosines.

    From the project's generator, the `hertzwheel_tracks` package (python/, installed in the
    venv by `make venv`); failing that from the older `examples/track.py`; failing both, from the
    same formula here (MODEL.md section 5, equal bins, phases from default_rng(seed)).
    """
    t = np.arange(int(round(duration / h)) + 1) * h
    length = SPEED * duration
    try:
        import hertzwheel_tracks

        profile = hertzwheel_tracks.fra_track(5, lambda_min=0.2, lambda_max=100.0, n_waves=2000, seed=seed)
        repeat = getattr(profile, "repeat_length", math.inf)
        assert repeat > length, f"the profile repeats after {repeat} m, within the {length} m run"
        r = profile.at_speed(SPEED)(t)[0]
        return t, r, f"hertzwheel_tracks.fra_track(5, lambda_min=0.2, lambda_max=100, n_waves=2000, seed={seed}), rms {r.std() * 1e3:.2f} mm"
    except ImportError:
        pass
    try:
        sys.path.insert(0, str(HERE))
        import track

        profile = track.synthesize(track_class=5, lambda_min=0.2, lambda_max=100.0, n_waves=2000, seed=seed)
        assert profile.repeat_length > length, "the profile must not repeat within the run"
        r, _ = track.rail_input(profile, SPEED, t)
        return t, r, f"examples/track.py: FRA class 5, 0.2-100 m, 2000 cosines, seed {seed}, rms {r.std() * 1e3:.2f} mm"
    except ImportError:
        pass
    rng = np.random.default_rng(seed)
    lo, hi, n = 2 * np.pi / 100.0, 2 * np.pi / 0.2, 2000
    d_omega = (hi - lo) / n
    omega = lo + (np.arange(n) + 0.5) * d_omega
    psd = 1e-4 * 0.25 * 0.2095 * 0.8245**2 / (omega**2 * (omega**2 + 0.8245**2))
    amplitude, phase = np.sqrt(2 * psd * d_omega), rng.uniform(0, 2 * np.pi, n)
    r = np.array([np.sum(amplitude * np.cos(omega * SPEED * ti + phase)) for ti in t])
    return t, r, f"own sum of cosines (FRA class 5, 0.2-100 m, 2000 cosines, seed {seed}), rms {r.std() * 1e3:.2f} mm"


# --------------------------------------------------------------------------------------------
# Runs. Each returns (x at the communication points, extra info); `timed` adds the times.


class Context:
    """Everything the runs share: the rail, HertzWheel's constants, the unzipped FMUs."""

    def __init__(self, duration, hw_fmu, workdir):
        self.t, self.r, self.track_source = rail_samples(duration, H)
        self.n = len(self.t) - 1
        self.slope = np.diff(self.r) / H
        self.r_list, self.slope_list = self.r.tolist(), self.slope.tolist()
        self.hw_md = read_model_description(hw_fmu)
        self.hw_vr = {v.name: v.valueReference for v in self.hw_md.modelVariables}
        self.hw_dir = extract(hw_fmu, unzipdir=str(workdir / "hertzwheel"))
        self.py_fmu = build_pythonfmu(workdir)
        self.py_md = read_model_description(self.py_fmu)
        self.py_vr = {v.name: v.valueReference for v in self.py_md.modelVariables}
        self.py_dir = extract(self.py_fmu, unzipdir=str(workdir / "pythonfmu"))
        fmu = self.hertzwheel(1e-8)
        self.K, self.z, self.omega0, self.f0 = fmu.getReal([self.hw_vr[n] for n in ("K", "z_static", "omega0", "f0")])
        fmu.terminate()
        fmu.freeInstance()
        self.mass, self.force = REALISTIC["m"], REALISTIC["F_preload"]
        self.x0, self.v0 = self.r_list[0] + self.z, self.slope_list[0]

    def hertzwheel(self, tolerance):
        """An initialized HertzWheel instance with the realistic preset and the rail at t = 0."""
        vr = self.hw_vr
        fmu = FMU2Slave(guid=self.hw_md.guid, unzipDirectory=self.hw_dir, modelIdentifier="HertzWheel", instanceName="hw")
        fmu.instantiate()
        fmu.setupExperiment(tolerance=tolerance, startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr[k] for k in REALISTIC], list(REALISTIC.values()))
        fmu.setInteger([vr["stiffness_model"]], [3])
        fmu.setReal([vr["r"]], [self.r_list[0]])
        fmu.setRealInputDerivatives([vr["r"]], [1], [self.slope_list[0]])
        fmu.exitInitializationMode()
        return fmu


def build_pythonfmu(workdir):
    """Builds examples/pythonfmu_wheel.py with pythonfmu; returns the .fmu path."""
    out = workdir / "pythonfmu-build"
    command = [sys.executable, "-m", "pythonfmu", "build", "-f", str(HERE / "pythonfmu_wheel.py"), "-d", str(out)]
    subprocess.run(command, check=True, capture_output=True, text=True)
    return str(out / "HertzWheelPy.fmu")


def timed(run, *args, **kwargs):
    gc.collect()
    wall, cpu = time.perf_counter(), time.process_time()
    x, info = run(*args, **kwargs)
    return x, time.perf_counter() - wall, time.process_time() - cpu, info


def hertzwheel_fmpy(ctx, tolerance, lean=False, step=True):
    """HertzWheel through fmpy. `lean`: fmpy's ctypes functions with preallocated buffers
    instead of the high-level methods (which build ctypes arrays on every call). `step=False`
    leaves out doStep: the master's own cost."""
    fmu = ctx.hertzwheel(tolerance)
    vr = ctx.hw_vr
    n, h, rs, ss = ctx.n, H, ctx.r_list, ctx.slope_list
    x = np.empty(n + 1)
    x[0] = fmu.getReal([vr["x"]])[0]
    wall, cpu = time.perf_counter(), time.process_time()
    if lean:
        dll, c = fmu.dll, fmu.component
        set_real, set_der, do_step, get_real = dll.fmi2SetReal, dll.fmi2SetRealInputDerivatives, dll.fmi2DoStep, dll.fmi2GetReal
        vr_r, vr_x = (ctypes.c_uint * 1)(vr["r"]), (ctypes.c_uint * 1)(vr["x"])
        order, value, out = (ctypes.c_int * 1)(1), (ctypes.c_double * 1)(), (ctypes.c_double * 1)()
        for k in range(n):
            value[0] = rs[k]
            status = set_real(c, vr_r, 1, value)
            value[0] = ss[k]
            status |= set_der(c, vr_r, 1, order, value)
            if step:
                status |= do_step(c, k * h, h, 1)
            status |= get_real(c, vr_x, 1, out)
            if status:
                raise RuntimeError(f"status {status} at step {k}")
            x[k + 1] = out[0]
    else:
        r_vr, x_vr = [vr["r"]], [vr["x"]]
        for k in range(n):
            fmu.setReal(r_vr, [rs[k]])
            fmu.setRealInputDerivatives(r_vr, [1], [ss[k]])
            if step:
                fmu.doStep(k * h, h)
            x[k + 1] = fmu.getReal(x_vr)[0]
    loop = (time.perf_counter() - wall, time.process_time() - cpu)
    steps, evaluations, losses = fmu.getInteger([vr["solver_steps"], vr["solver_evaluations"], vr["contact_losses"]])
    fmu.terminate()
    fmu.freeInstance()
    return x, {"loop": loop, "steps": steps, "evaluations": evaluations, "contact_losses": losses}


def pythonfmu_fmpy(ctx, tolerance, solver, step=True, lean=False):
    """HertzWheelPy through the same fmpy loops as HertzWheel; `step=False`: without doStep."""
    vr = ctx.py_vr
    fmu = FMU2Slave(guid=ctx.py_md.guid, unzipDirectory=ctx.py_dir, modelIdentifier="HertzWheelPy", instanceName="py")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    names = ["m", "F_preload", "K", "tolerance", "r", "r_rate"]
    fmu.setReal([vr[k] for k in names], [ctx.mass, ctx.force, ctx.K, tolerance, ctx.r_list[0], ctx.slope_list[0]])
    fmu.setInteger([vr["solver"]], [solver])
    fmu.exitInitializationMode()
    n, h, rs, ss = ctx.n, H, ctx.r_list, ctx.slope_list
    x = np.empty(n + 1)
    x[0] = fmu.getReal([vr["x"]])[0]
    inputs, x_vr = [vr["r"], vr["r_rate"]], [vr["x"]]
    wall, cpu = time.perf_counter(), time.process_time()
    if lean:
        dll, c = fmu.dll, fmu.component
        set_real, do_step, get_real = dll.fmi2SetReal, dll.fmi2DoStep, dll.fmi2GetReal
        vr_in, vr_x = (ctypes.c_uint * 2)(*inputs), (ctypes.c_uint * 1)(*x_vr)
        values, out = (ctypes.c_double * 2)(), (ctypes.c_double * 1)()
        for k in range(n):
            values[0], values[1] = rs[k], ss[k]
            status = set_real(c, vr_in, 2, values)
            if step:
                status |= do_step(c, k * h, h, 1)
            status |= get_real(c, vr_x, 1, out)
            if status:
                raise RuntimeError(f"status {status} at step {k}")
            x[k + 1] = out[0]
    else:
        for k in range(n):
            fmu.setReal(inputs, [rs[k], ss[k]])
            if step:
                fmu.doStep(k * h, h)
            x[k + 1] = fmu.getReal(x_vr)[0]
    loop = (time.perf_counter() - wall, time.process_time() - cpu)
    steps, evaluations = fmu.getInteger([vr["solver_steps"], vr["solver_evaluations"]])
    fmu.terminate()
    fmu.freeInstance()
    return x, {"loop": loop, "steps": steps, "evaluations": evaluations}


def scipy_tolerances(ctx, tolerance):
    """HertzWheel's error control for solve_ivp: absolute tolerance * (z*, z* omega0), rtol below it."""
    return max(1e-3 * tolerance, 2.3e-14), [tolerance * ctx.z, tolerance * ctx.z * ctx.omega0]


def scipy_segments(ctx, tolerance, method, carry_step=True, rtol=None, atol=None):
    """solve_ivp from every sample to the next (the rail's slope changes there)."""
    if rtol is None:
        rtol, atol = scipy_tolerances(ctx, tolerance)
    K, m, F, sqrt = ctx.K, ctx.mass, ctx.force, math.sqrt
    n, h, rs, ss = ctx.n, H, ctx.r_list, ctx.slope_list
    x = np.empty(n + 1)
    y = [ctx.x0, ctx.v0]
    x[0] = y[0]
    step, evaluations, steps = None, 0, 0
    for k in range(n):
        t0, t1 = k * h, (k + 1) * h
        rk, sk = rs[k], ss[k]

        def rhs(t, y):
            d = y[0] - (rk + sk * (t - t0))
            return [y[1], (F - K * d * sqrt(d)) / m if d > 0.0 else F / m]

        options = {"first_step": min(step, t1 - t0)} if (carry_step and step) else {}
        solution = solve_ivp(rhs, (t0, t1), y, method=method, rtol=rtol, atol=atol, **options)
        if not solution.success:
            raise RuntimeError(solution.message)
        y = solution.y[:, -1]
        x[k + 1] = y[0]
        if len(solution.t) > 2:
            step = solution.t[-2] - solution.t[-3]
        evaluations += solution.nfev
        steps += len(solution.t) - 1
    return x, {"steps": steps, "evaluations": evaluations}


def scipy_whole(ctx, tolerance, method):
    """One solve_ivp call over the whole run, the rail formula picked by the sample interval."""
    rtol, atol = scipy_tolerances(ctx, tolerance)
    K, m, F, sqrt = ctx.K, ctx.mass, ctx.force, math.sqrt
    h, rs, ss, last = H, ctx.r_list, ctx.slope_list, ctx.n - 1

    def rhs(t, y):
        k = min(int(t / h), last)
        d = y[0] - (rs[k] + ss[k] * (t - k * h))
        return [y[1], (F - K * d * sqrt(d)) / m if d > 0.0 else F / m]

    solution = solve_ivp(rhs, (0.0, ctx.n * h), [ctx.x0, ctx.v0], method=method, t_eval=ctx.t, rtol=rtol, atol=atol)
    if not solution.success:
        raise RuntimeError(solution.message)
    return solution.y[0], {"steps": len(solution.t), "evaluations": solution.nfev}


def cost_at_error(candidates, error):
    """CPU time of a method at `error`, from its runs: log-log interpolation on its Pareto front
    (no run both more accurate and cheaper). Returns (cpu, how, tolerances used)."""
    front, best = [], math.inf
    for run in sorted(candidates, key=lambda r: r["error"]):  # most accurate first
        if run["cpu"] < best:
            front.append(run)
            best = run["cpu"]
    if front[-1]["error"] < error:  # even its cheapest run is more accurate than `error`
        return front[-1]["cpu"], "always more accurate", f"{front[-1]['tolerance']:.0e}"
    if front[0]["error"] > error:  # never reaches `error`: its most accurate run
        return front[0]["cpu"], "never as accurate", f"{front[0]['tolerance']:.0e}"
    for tight, loose in zip(front, front[1:]):
        if tight["error"] <= error <= loose["error"]:
            if loose["error"] == tight["error"]:
                return tight["cpu"], "interpolated", f"{tight['tolerance']:.0e}"
            w = math.log(loose["error"] / error) / math.log(loose["error"] / tight["error"])
            cpu = math.exp((1 - w) * math.log(loose["cpu"]) + w * math.log(tight["cpu"]))
            return cpu, "interpolated", f"{loose['tolerance']:.0e}..{tight['tolerance']:.0e}".replace("e-0", "e-")
    return front[0]["cpu"], "interpolated", f"{front[0]['tolerance']:.0e}"


# --------------------------------------------------------------------------------------------


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--fmu", default=str(ROOT / "target/fmu/HertzWheel.fmu"))
    parser.add_argument("--out", default=str(ROOT / "out/bench"))
    parser.add_argument("--duration", type=float, default=10.0, help="simulated seconds (default 10)")
    parser.add_argument("--quick", action="store_true", help="fewer tolerances (about a minute)")
    args = parser.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    warnings.simplefilter("ignore", category=UserWarning)
    started = time.perf_counter()
    load_before = os.getloadavg()

    workdir = Path(tempfile.mkdtemp(prefix="hertzwheel-bench-"))
    try:
        ctx = Context(args.duration, args.fmu, workdir)
        runs = measure(ctx, args.quick)
    finally:
        shutil.rmtree(workdir, ignore_errors=True)
    report(ctx, runs, out, args, started, load_before)


def measure(ctx, quick):
    print(f"HertzWheel Python benchmark: {ctx.n} steps of {H * 1e3:g} ms ({ctx.n * H:g} s), realistic preset, FRA class 5 at 100 km/h")
    print(f"  rail: {ctx.track_source}; piecewise linear between the 1 ms samples")
    print(f"  K = {ctx.K:.6e} N/m^1.5, z* = {ctx.z * 1e6:.3f} um, f0 = {ctx.f0:.1f} Hz")
    print("  measuring (the slow ones take a while) ...", flush=True)
    runs = []

    def record(method, family, tolerance, result, repeats=1, **meta):
        x, wall, cpu, info = result
        run = {"method": method, "family": family, "tolerance": tolerance, "wall": wall, "cpu": cpu, "x": x, "repeats": repeats, **info, **meta}
        runs.append(run)
        print(f"    {method:<38} tol {tolerance:7.0e}  cpu {cpu:7.3f} s  wall {wall:7.3f} s", flush=True)
        return run

    # The reference first, and HertzWheel at 1e-13 as its check.
    reference = timed(scipy_segments, ctx, 1e-13, "DOP853", rtol=1e-13, atol=[1e-16 * ctx.z, 1e-16 * ctx.z * ctx.omega0])
    ctx.x_ref = reference[0]
    ctx.reference_cpu = reference[2]
    print(f"    reference: scipy DOP853 rtol 1e-13 per sample interval, {reference[2]:.1f} s CPU")

    def hw(tolerance, lean, repeats=3, step=True):
        results = [timed(hertzwheel_fmpy, ctx, tolerance, lean=lean, step=step) for _ in range(repeats)]
        results.sort(key=lambda r: r[2])
        return results[len(results) // 2]

    hw_tolerances = [1e-4, 1e-6, 1e-8, 1e-9, 1e-10, 1e-12, 1e-13] if not quick else [1e-6, 1e-8, 1e-10, 1e-13]
    for tolerance in hw_tolerances:
        record("HertzWheel.fmu, fmpy FMU2Slave", "hertzwheel", tolerance, hw(tolerance, lean=False), repeats=3)
        record("HertzWheel.fmu, fmpy lean ctypes", "hertzwheel-lean", tolerance, hw(tolerance, lean=True), repeats=3)
    ctx.master_only = {
        "FMU2Slave": hw(1e-8, lean=False, step=False),
        "lean": hw(1e-8, lean=True, step=False),
        "HertzWheelPy": timed(pythonfmu_fmpy, ctx, 1e-8, 2, step=False),
    }

    # The competitors: a sweep fine enough that the matched run is not much more accurate than E.
    sweep = [1e-6, 1e-8, 1e-9, 1e-10] if not quick else [1e-8, 1e-9, 1e-10]
    for tolerance in ([1e-6, 1e-7, 1e-8, 1e-9, 1e-10, 1e-11, 1e-12] if not quick else sweep):
        record("HertzWheelPy (PythonFMU), DOPRI5", "pythonfmu-dopri5", tolerance, timed(pythonfmu_fmpy, ctx, tolerance, 2))
        record("HertzWheelPy (PythonFMU), DOPRI5, lean", "pythonfmu-dopri5-lean", tolerance, timed(pythonfmu_fmpy, ctx, tolerance, 2, lean=True))
    for tolerance in sweep:
        record("HertzWheelPy (PythonFMU), solve_ivp", "pythonfmu-solve_ivp", tolerance, timed(pythonfmu_fmpy, ctx, tolerance, 1))
    for tolerance in sweep:
        record("solve_ivp DOP853, per sample interval", "scipy-DOP853-segments", tolerance, timed(scipy_segments, ctx, tolerance, "DOP853"))
    for tolerance in sweep:
        record("solve_ivp LSODA, per sample interval", "scipy-LSODA-segments", tolerance, timed(scipy_segments, ctx, tolerance, "LSODA", carry_step=False))
    # One call over the whole run steps across every kink of the rail: slow, so one tolerance.
    for tolerance in [1e-10] if not quick else []:
        record("solve_ivp DOP853, one call", "scipy-DOP853-whole", tolerance, timed(scipy_whole, ctx, tolerance, "DOP853"))
        record("solve_ivp LSODA, one call", "scipy-LSODA-whole", tolerance, timed(scipy_whole, ctx, tolerance, "LSODA"))
    for run in runs:
        run["error"] = float(np.max(np.abs(run["x"] - ctx.x_ref)) / ctx.z)
    return runs


def report(ctx, runs, out, args, started, load_before):
    def find(family, tolerance):
        return next(r for r in runs if r["family"] == family and r["tolerance"] == tolerance)

    hw = find("hertzwheel", 1e-8)
    hw_lean = find("hertzwheel-lean", 1e-8)
    check = find("hertzwheel", 1e-13)
    losses = {r["contact_losses"] for r in runs if r["family"] == "hertzwheel"}
    E = hw["error"]
    print()
    print(f"Reference check: HertzWheel at tolerance 1e-13 differs from the scipy reference by {check['error']:.2e} z*")
    print(f"HertzWheel contact_losses in every run: {sorted(losses)} (0: the wheel never leaves the rail)")
    master = ctx.master_only
    print(f"The loop without doStep (fmpy's calls and the FMU's sets and gets): FMU2Slave {master['FMU2Slave'][2]:.3f} s CPU, lean {master['lean'][2]:.3f} s CPU "
          f"of HertzWheel's {hw['cpu']:.3f} s and {hw_lean['cpu']:.3f} s; HertzWheelPy's loop without doStep {master['HertzWheelPy'][2]:.3f} s")

    # Matched accuracy.
    families = [
        ("pythonfmu-dopri5", "HertzWheelPy (PythonFMU), DOPRI5", TARGET_PYTHONFMU),
        ("pythonfmu-solve_ivp", "HertzWheelPy (PythonFMU), solve_ivp", TARGET_PYTHONFMU),
        ("scipy-DOP853-segments", "solve_ivp DOP853, per sample interval", TARGET_SOLVE_IVP),
        ("scipy-LSODA-segments", "solve_ivp LSODA, per sample interval", TARGET_SOLVE_IVP),
        ("scipy-DOP853-whole", "solve_ivp DOP853, one call", TARGET_SOLVE_IVP),
        ("scipy-LSODA-whole", "solve_ivp LSODA, one call", TARGET_SOLVE_IVP),
    ]
    print()
    print(f"1. Matched accuracy, {ctx.n * H:g} s simulated. HertzWheel at its default tolerance 1e-8 has error E = {E:.2e} z*.")
    print("   For each other method: its CPU time at error E, interpolated (log-log) between the two runs of its tolerance")
    print("   sweep that bracket E on its work-precision front; ratio = that time / HertzWheel's CPU time. Wall times and")
    print("   every run are in table 2.")
    print(f"   {'method':<40} {'tol':>10} {'error/z*':>9} {'CPU s':>8} {'wall s':>8} {'ratio':>7} {'ratio':>7}  {'target':>6}  verdict")
    print(f"   {'':<40} {'':>10} {'':>9} {'':>8} {'':>8} {'FMU2Sl.':>7} {'lean':>7}")
    print(f"   {hw['method']:<40} {1e-8:10.0e} {E:9.2e} {hw['cpu']:8.3f} {hw['wall']:8.3f} {1:7.2f} {hw['cpu'] / hw_lean['cpu']:7.2f}")
    print(f"   {hw_lean['method']:<40} {1e-8:10.0e} {hw_lean['error']:9.2e} {hw_lean['cpu']:8.3f} {hw_lean['wall']:8.3f} {hw_lean['cpu'] / hw['cpu']:7.2f} {1:7.2f}")
    matched = {}
    for family, label, target in families:
        candidates = [r for r in runs if r["family"] == family]
        if not candidates:
            continue
        cpu, note, tolerance_text = cost_at_error(candidates, E)
        ratio = cpu / hw["cpu"]
        if family.startswith("pythonfmu"):  # like with like: HertzWheelPy under the lean loop too, if measured
            lean_runs = [r for r in runs if r["family"] == family + "-lean"]
            ratio_lean = cost_at_error(lean_runs, E)[0] / hw_lean["cpu"] if lean_runs else float("nan")
        else:
            ratio_lean = cpu / hw_lean["cpu"]
        matched[family] = {"cpu_at_E": cpu, "how": note, "ratio": ratio, "ratio_lean": ratio_lean, "target": target}
        bound = {"interpolated": "", "never as accurate": ">=", "always more accurate": "<="}[note]
        remark = {"interpolated": "", "never as accurate": "  (never reaches E: its most accurate run)",
                  "always more accurate": "  (more accurate than E at every tolerance: its cheapest run)"}[note]
        lean_text = "-" if math.isnan(ratio_lean) else bound + format(ratio_lean, ".1f")
        print(f"   {label:<40} {tolerance_text:>10} {E:9.2e} {cpu:8.3f} {'':>8} {bound + format(ratio, '.1f'):>7} {lean_text:>7}"
              f"  >= {target:>3.0f}x  {'MET' if ratio >= target else 'MISSED'}{remark}")
    print("   (verdicts on the FMU2Slave loop, the plain fmpy master; 'lean': both FMUs driven through fmpy's ctypes")
    print("    functions with preallocated buffers, HertzWheelPy's DOPRI5 measured that way too; scipy has no master)")

    print()
    for prefix, label, target in [("pythonfmu", "the PythonFMU equivalent (its faster integrator)", TARGET_PYTHONFMU),
                                  ("scipy", "solve_ivp (its fastest way)", TARGET_SOLVE_IVP)]:
        pool = {f: m for f, m in matched.items() if f.startswith(prefix)}
        if pool:
            family, m = min(pool.items(), key=lambda kv: kv[1]["ratio"])
            print(f"   target: HertzWheel >= {target:.0f}x faster than {label} at equal accuracy: {m['ratio']:.1f}x vs {family} "
                  f"({m['ratio_lean']:.1f}x with the lean loops): {'MET' if m['ratio'] >= target else 'MISSED'}")
            if prefix == "pythonfmu":
                # What any FMU could reach through this master: its own calls bound the ratio.
                ceiling = m["cpu_at_E"] / master["FMU2Slave"][2]
                print(f"     ceiling through fmpy's FMU2Slave: an FMU whose doStep cost nothing would be {ceiling:.1f}x faster "
                      f"(the master's own calls take {master['FMU2Slave'][2]:.3f} s of HertzWheel's {hw['cpu']:.3f} s)")
    # Work-precision.
    print()
    print(f"2. Work-precision: every run (error against the reference; CPU and wall seconds for the {ctx.n * H:g} s run)")
    print(f"   {'method':<40} {'tol':>7} {'error/z*':>9} {'CPU s':>8} {'wall s':>8} {'steps':>9} {'evals':>9}")
    for run in runs:
        print(f"   {run['method']:<40} {run['tolerance']:7.0e} {run['error']:9.2e} {run['cpu']:8.3f} {run['wall']:8.3f} "
              f"{run.get('steps', 0):>9} {run.get('evaluations', 0):>9}")

    plot(runs, E, out / "work_precision.png", ctx)
    record = {
        "scenario": {"duration": ctx.n * H, "h": H, "speed": SPEED, "preset": REALISTIC, "track": ctx.track_source,
                     "K": ctx.K, "z_static": ctx.z, "omega0": ctx.omega0},
        "reference_cpu": ctx.reference_cpu,
        "runs": [{k: v for k, v in r.items() if k != "x"} for r in runs],
        "matched": matched,
        "environment": {"python": platform.python_version(), "numpy": np.__version__, "scipy": __import__("scipy").__version__,
                        "fmpy": fmpy.__version__, "cpus": os.cpu_count(), "load_before": load_before, "load_after": os.getloadavg()},
    }
    (out / "bench_python.json").write_text(json.dumps(record, indent=1))
    print()
    print(f"wrote {out / 'work_precision.png'} and {out / 'bench_python.json'}; "
          f"load average {load_before[0]:.1f} before, {os.getloadavg()[0]:.1f} after; {time.perf_counter() - started:.0f} s in all")


def plot(runs, E, path, ctx):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8.5, 7.0))
    styles = {
        "hertzwheel": ("HertzWheel.fmu, fmpy FMU2Slave", "o-", "C0"),
        "hertzwheel-lean": ("HertzWheel.fmu, fmpy lean ctypes", "o--", "C0"),
        "pythonfmu-dopri5": ("HertzWheelPy (PythonFMU), DOPRI5", "s-", "C1"),
        "pythonfmu-dopri5-lean": ("HertzWheelPy (PythonFMU), DOPRI5, fmpy lean ctypes", "s--", "C1"),
        "pythonfmu-solve_ivp": ("HertzWheelPy (PythonFMU), solve_ivp DOP853", "D-", "C4"),
        "scipy-DOP853-segments": ("solve_ivp DOP853, per sample interval", "^-", "C2"),
        "scipy-LSODA-segments": ("solve_ivp LSODA, per sample interval", "v-", "C3"),
        "scipy-DOP853-whole": ("solve_ivp DOP853, one call", "^", "C2"),
        "scipy-LSODA-whole": ("solve_ivp LSODA, one call", "v", "C3"),
    }
    for family, (label, style, color) in styles.items():
        pool = sorted((r for r in runs if r["family"] == family), key=lambda r: r["tolerance"])
        if not pool:
            continue
        ax.plot([r["error"] for r in pool], [r["cpu"] for r in pool], style, color=color, label=label,
                mfc="none" if style.endswith("--") or len(style) == 1 else color)
        for r in pool:
            ax.annotate(f"{r['tolerance']:.0e}", (r["error"], r["cpu"]), textcoords="offset points", xytext=(4, 3), fontsize=6, color=color)
    for name, style in (("FMU2Slave", "-"), ("lean", "--")):
        ax.axhline(ctx.master_only[name][2], color="C0", ls=style, lw=0.8, alpha=0.5)
        ax.text(0.01, ctx.master_only[name][2], f"  the loop without doStep ({name})", fontsize=6,
                color="C0", alpha=0.8, transform=ax.get_yaxis_transform(), va="bottom")
    ax.axvline(E, color="gray", ls=":", lw=1)
    ax.text(E, 0.02, "  HertzWheel at its default 1e-8", rotation=90, fontsize=7, color="gray",
            transform=ax.get_xaxis_transform(), va="bottom")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("error: max |x - x_ref| / z* at the communication points")
    ax.set_ylabel(f"CPU seconds for {ctx.n * H:g} s simulated")
    ax.set_title("Work-precision, realistic preset on FRA class 5 at 100 km/h, 1 ms steps\n(labels: tolerance)", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


if __name__ == "__main__":
    main()
