"""The source paper's case benchmarked: bridges B2 and B5, two AASHTO HS20-44 trucks side by
side at 20 m/s over the 0.0381 m faulting step, one TMD (1 % of the first modal mass, the
paper's tuning) at mid-span, 20 deck modes.

    python benchmarks/paper_case.py --quick   # 8-15 min on 2 CPU cores
    python benchmarks/paper_case.py           # more rows in the accuracy table, more repeats
    python benchmarks/paper_case.py --report-only

Measures, per bridge: compile time; one passage with the fast settings (jaxbridge's
exponential RK4 loop, `etdrk4`: every one of the 20 deck modes dynamic and its free vibration
exact, 12 steps per period of the trucks' highest frequency), with jaxbridge's plain RK4 loop
(modes up to 50 Hz dynamic, the rest quasi-static, 12 steps per period of the highest dynamic
mode) and with diffrax (RK4 with those steps, Tsit5); the same model in NumPy/SciPy
(`solve_ivp` RK45 on all 20 modes and on the modes up to 50 Hz; NumPy loops of RK4 and ETDRK4
with jaxbridge's steps, as a check of the same equations); a 256-speed sweep on one device and
on two host devices; the gradient of a smooth peak with respect to TMD frequency and damping
(reverse and forward mode) over the forward cost; and accuracy against cost (solver, dynamic
modes by cutoff, steps per period) against a converged reference (Tsit5 at rtol 1e-10, every
mode dynamic).

Writes the key "paper_case" of `benchmarks/results.json` and its section of
`benchmarks/README.md` (`report.py`); `--report-only` rebuilds that section from the record.
"""

import argparse
import dataclasses
import json
import os
import subprocess
import sys
import time

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import report
from models import PaperCaseModel

import jaxbridge as jb

BRIDGES = ("B2", "B5")
SPEED = 20.0
FREE = 1.0  # [s] after the last axle leaves
N_SAVE = 501
SPEED_RANGE = (10.0, 35.0)
# The fast settings: exponential steps (every deck mode's free vibration exact), all 20 modes
# dynamic, 12 steps per period of the trucks' highest frequency (14.7 Hz).
FAST = dict(solver="etdrk4", n_save=N_SAVE, steps_per_period=12.0)
# The fastest plain RK4 of the previous benchmark: modes up to 50 Hz dynamic, the rest
# quasi-static, 12 steps per period of the highest dynamic mode.
RK4_FAST = dict(solver="rk4", n_save=N_SAVE, steps_per_period=12.0, dynamic_cutoff=50.0)
REFERENCE = dict(solver="tsit5", n_save=N_SAVE, rtol=1e-10, atol=1e-13, max_steps=400_000)


def paper_system(name: str, speed: float = SPEED, tmd_params=None):
    """(bridge, CoupledSystem, t_end) of the paper's side-by-side case on bridge `name`."""
    ps = jb.studies.PaperSettings(speed=speed)
    bridge = jb.presets.bridge(name, n_modes=ps.n_modes)
    tmd = jb.studies.paper_tmd(bridge, ps)
    if tmd_params is not None:
        tmd = jb.TMD(tmd.mass, tmd_params[0], tmd_params[1], tmd.x, tmd.y)
    road = jb.FaultingStep(ps.step_height, 0.0, ps.step_length)
    system = jb.build_system(bridge, jb.studies.paper_fleets(ps)["side_by_side"], tmds=[tmd],
                             road=road)
    return bridge, system, jb.crossing_time(system) + FREE


def timed_passage(system, t_end, settings, repeats):
    """(compile s, best run s, Result) of `solve_system` with `settings`."""
    # Under jit the bridge's frequencies are traced: resolve the cutoff and the steps first.
    settings = settings.for_bridge(system.bridge)
    n_steps = settings.fixed_steps(system, t_end) if settings.fixed_step else None
    fn = eqx.filter_jit(lambda s: jb.solve_system(s, t_end, settings, n_steps=n_steps))
    t0 = time.perf_counter()
    res = jax.block_until_ready(fn(system))
    first = time.perf_counter() - t0
    run = report.best_of(lambda: fn(system), repeats)
    return max(first - run, 0.0), run, res


def mid_shapes(bridge, n_dynamic):
    """The lowest `n_dynamic` mode shapes at mid-span on the centreline."""
    selection = jb.ModeSelection(bridge, tuple(range(n_dynamic)))
    return np.asarray(selection.mode_shapes(float(bridge.span) / 2, 0.0))


def measures(res, bridge):
    mid = float(bridge.span) / 2
    w = np.asarray(res.deflection(mid, 0.0))
    a = np.asarray(res.acceleration(mid, 0.0))
    return w, a


def errors(res, bridge, ref):
    """Relative errors against the reference: peak deflection, peak |acceleration|, and the
    largest deflection difference over the record (each over the reference's peak)."""
    w, a = measures(res, bridge)
    w_ref, a_ref = ref
    return {"peak_deflection": float(abs(w.max() / w_ref.max() - 1)),
            "peak_acceleration": float(abs(np.abs(a).max() / np.abs(a_ref).max() - 1)),
            "deflection_history": float(np.max(np.abs(w - w_ref)) / w_ref.max())}


# ---------------------------------------------------------------------------------------------
# The benchmark
# ---------------------------------------------------------------------------------------------


def bench_bridge(name, quick, repeats):
    log = lambda msg: print(f"[{time.perf_counter() - T0:6.1f} s] {name}: {msg}",  # noqa: E731
                            flush=True)
    bridge, system, t_end = paper_system(name)
    out = {"t_end_s": t_end, "frequencies_hz": np.asarray(bridge.frequencies).round(2).tolist()}
    fast, rk4 = jb.SolverSettings(**FAST), jb.SolverSettings(**RK4_FAST)
    n_rk4 = rk4.for_bridge(bridge).dynamic_modes
    n_steps, fixed_steps = fast.fixed_steps(system, t_end), rk4.fixed_steps(bridge, t_end)
    out.update(dynamic_modes=bridge.n_modes, steps=n_steps,
               step_frequency_hz=float(fast.step_frequency(system)),
               rk4_dynamic_modes=n_rk4, fixed_steps=fixed_steps)

    _, ref_s, ref_res = timed_passage(system, t_end, jb.SolverSettings(**REFERENCE), 1)
    ref = measures(ref_res, bridge)
    out["reference"] = {"run_s": ref_s, "steps": int(ref_res.num_steps),
                        "peak_deflection_mm": 1e3 * float(ref[0].max()),
                        "peak_acceleration_m_s2": float(np.abs(ref[1]).max())}
    log(f"reference {ref_s:.1f} s, peak {1e3 * ref[0].max():.4f} mm")

    rows, results = {}, {}
    for label, settings in (
            ("etdrk4", fast), ("rk4", rk4),
            ("rk4-diffrax", jb.SolverSettings(**{**RK4_FAST, "solver": "rk4-diffrax"})),
            ("tsit5", jb.SolverSettings("tsit5", n_save=N_SAVE, rtol=1e-6, atol=1e-9,
                                        dynamic_cutoff=50.0))):
        compile_s, run_s, results[label] = timed_passage(system, t_end, settings, repeats)
        rows[label] = {"compile_s": compile_s, "run_s": run_s,
                       "steps": int(results[label].num_steps),
                       "errors": errors(results[label], bridge, ref)}
        log(f"{label:12s} compile {compile_s:5.2f} s run {run_s * 1e3:7.1f} ms "
            f"({int(results[label].num_steps)} steps)")
    out["passage"] = rows

    # The same model in NumPy/SciPy: all 20 modes dynamic (what etdrk4 integrates) and the
    # modes up to 50 Hz (what the RK4 row integrates).
    numpy_rows = {}
    for n_dyn, runs in ((bridge.n_modes, (("scipy_rk45", dict(method="RK45")),
                                          ("numpy_etdrk4", dict(method="etdrk4",
                                                                n_steps=n_steps)))),
                        (n_rk4, (("scipy_rk45_to_50hz", dict(method="RK45")),
                                 ("numpy_rk4", dict(method="rk4", n_steps=fixed_steps))))):
        model = PaperCaseModel(system, n_dyn, N_SAVE)
        phi_mid = mid_shapes(bridge, n_dyn)
        for label, kw in runs:
            t0 = time.perf_counter()
            q = model.solve(t_end, **kw)
            numpy_rows[label] = {"run_s": time.perf_counter() - t0, "dynamic_modes": n_dyn,
                                 "_w": q @ phi_mid}
            log(f"{label:18s} {numpy_rows[label]['run_s']:.2f} s")
    # Same equations: jaxbridge's dynamic-mode deflection against NumPy's (same steps).
    for label, ours, n_dyn in (("etdrk4", "numpy_etdrk4", bridge.n_modes),
                               ("rk4", "numpy_rk4", n_rk4)):
        phi_mid = mid_shapes(bridge, n_dyn)
        w_jax = np.asarray(results[label].q)[:, :n_dyn] @ phi_mid
        w_np = numpy_rows[ours].pop("_w")
        numpy_rows[f"max_difference_{ours}_vs_jaxbridge_{label}"] = float(
            np.max(np.abs(w_np - w_jax)) / np.max(np.abs(w_jax)))
    for label in ("scipy_rk45", "scipy_rk45_to_50hz"):
        numpy_rows[label].pop("_w")
    out["numpy_scipy"] = numpy_rows
    scipy_s = numpy_rows["scipy_rk45"]["run_s"]
    out["scipy_ratio_passage"] = scipy_s / rows["etdrk4"]["run_s"]
    out["scipy_to_50hz_ratio_passage"] = (numpy_rows["scipy_rk45_to_50hz"]["run_s"]
                                          / rows["etdrk4"]["run_s"])
    out["scipy_ratio_passage_over_tsit5"] = scipy_s / rows["tsit5"]["run_s"]
    out["numpy_rk4_ratio_passage"] = numpy_rows["numpy_rk4"]["run_s"] / rows["rk4"]["run_s"]
    out["numpy_etdrk4_ratio_passage"] = (numpy_rows["numpy_etdrk4"]["run_s"]
                                         / rows["etdrk4"]["run_s"])

    out["gradient"] = bench_gradient(name, repeats, log)
    out["accuracy"] = bench_accuracy(system, bridge, t_end, ref, quick, log)
    out["speeds"] = bench_speeds(name, log)
    return out


def bench_speeds(name, log):
    """The fast settings' errors at the ends of the sweep's speed range, against the reference
    at that speed (the uniform step meets the faulting ramp, 0.1 m, in 0.1 m / v)."""
    rows = []
    for speed in SPEED_RANGE:
        bridge, system, t_end = paper_system(name, speed=speed)
        ref = measures(jb.solve_system(system, t_end, jb.SolverSettings(**REFERENCE)), bridge)
        fast = jb.SolverSettings(**FAST)
        for n_steps in (fast.fixed_steps(system, t_end), 2 * fast.fixed_steps(system, t_end)):
            res = jb.solve_system(system, t_end, fast, n_steps=n_steps)
            rows.append({"speed_m_s": speed, "t_end_s": t_end, "steps": n_steps,
                         **errors(res, bridge, ref)})
            log(f"speed {speed:g} m/s, {n_steps} steps: peak {rows[-1]['peak_deflection']:.1e}, "
                f"acc {rows[-1]['peak_acceleration']:.1e}")
    return rows


def bench_gradient(name, repeats, log):
    """d/d(TMD frequency, damping) of a smooth peak of the mid-span deflection: reverse mode
    (checkpointed RK4) and forward mode (jacfwd), each over the forward cost."""
    bridge, system, t_end = paper_system(name)
    fast = jb.SolverSettings(**FAST).for_bridge(bridge)
    n_steps = fast.fixed_steps(system, t_end)
    tmd = system.tmds
    mid = float(bridge.span) / 2

    def peak(p, adjoint):
        tmds = eqx.tree_at(lambda t: (t.frequency, t.damping_ratio), tmd,
                           (tmd.frequency.at[0].set(p[0]), tmd.damping_ratio.at[0].set(p[1])))
        s = eqx.tree_at(lambda s: s.tmds, system, tmds)
        res = jb.solve_system(s, t_end, dataclasses.replace(fast, adjoint=adjoint),
                              n_steps=n_steps)
        return jb.smooth_max(res.deflection(mid, 0.0), 1e-5)

    p0 = jnp.array([float(tmd.frequency[0]), float(tmd.damping_ratio[0])])
    fns = {"forward": jax.jit(lambda p: peak(p, "checkpoint")),
           "reverse": jax.jit(jax.grad(lambda p: peak(p, "checkpoint"))),
           "forward_mode": jax.jit(jax.jacfwd(lambda p: peak(p, "forward")))}
    out = {}
    for label, fn in fns.items():
        t0 = time.perf_counter()
        value = jax.block_until_ready(fn(p0))
        first = time.perf_counter() - t0
        run = report.best_of(lambda fn=fn: fn(p0), repeats)
        out[label] = {"compile_s": max(first - run, 0.0), "run_s": run,
                      "value": np.asarray(value).tolist()}
        log(f"gradient {label:12s} compile {first - run:5.2f} s run {run * 1e3:7.1f} ms")
    out["reverse_over_forward"] = out["reverse"]["run_s"] / out["forward"]["run_s"]
    out["forward_mode_over_forward"] = out["forward_mode"]["run_s"] / out["forward"]["run_s"]
    g_r, g_f = np.asarray(out["reverse"]["value"]), np.asarray(out["forward_mode"]["value"])
    out["reverse_vs_forward_mode"] = float(np.max(np.abs(g_r - g_f)) / np.max(np.abs(g_f)))
    return out


def bench_accuracy(system, bridge, t_end, ref, quick, log):
    """Errors and run time for dynamic-mode cutoffs, RK4 steps per period and Tsit5
    tolerances, against the reference."""
    if quick:
        grid = [("etdrk4", None, spp) for spp in (12.0, 20.0, 40.0)]
        grid += [("rk4", c, spp) for c in (None, 50.0, 25.0) for spp in (8.0, 12.0, 20.0)]
        grid += [("tsit5", None, rtol) for rtol in (1e-5, 1e-7)]
    else:
        grid = [("etdrk4", c, spp) for c in (None, 50.0) for spp in (8.0, 12.0, 20.0, 40.0)]
        grid += [("rk4", c, spp) for c in (None, 100.0, 50.0, 25.0, 15.0)
                 for spp in (6.0, 8.0, 12.0, 20.0, 40.0)]
        grid += [("tsit5", c, rtol) for c in (None, 50.0) for rtol in (1e-5, 1e-6, 1e-7, 1e-8)]
    rows = []
    for solver, cutoff, knob in grid:
        if solver != "tsit5":
            settings = jb.SolverSettings(solver, n_save=N_SAVE, steps_per_period=knob,
                                         dynamic_cutoff=cutoff)
        else:
            settings = jb.SolverSettings("tsit5", n_save=N_SAVE, rtol=knob, atol=knob * 1e-3,
                                         dynamic_cutoff=cutoff)
        _, run_s, res = timed_passage(system, t_end, settings, 3)
        n_dyn = settings.for_bridge(bridge).dynamic_modes or bridge.n_modes
        row = {"solver": solver, "dynamic_cutoff_hz": cutoff, "dynamic_modes": n_dyn,
               ("rtol" if solver == "tsit5" else "steps_per_period"): knob,
               "steps": int(res.num_steps), "run_s": run_s, **errors(res, bridge, ref)}
        rows.append(row)
        log(f"accuracy {solver} cutoff {cutoff} {knob:g}: {run_s * 1e3:6.1f} ms, peak "
            f"{row['peak_deflection']:.1e}, acc {row['peak_acceleration']:.1e}")
    return rows


def sweep_once(name, n_speeds, shift=0.0):
    bridge, system, _ = paper_system(name)
    speeds = np.linspace(*SPEED_RANGE, n_speeds) + shift
    settings = jb.studies.PaperSettings()
    return jb.sweep(bridge, jb.studies.paper_fleets(settings)["side_by_side"], speeds=speeds,
                    tmds=[jb.studies.paper_tmd(bridge, settings)], road=system.road,
                    settings=jb.SolverSettings(**FAST), free_vibration=FREE, progress=False)


def bench_sweep(name, n_speeds, repeats):
    before = jb.trace_count("sweep")
    t0 = time.perf_counter()
    res = sweep_once(name, n_speeds)
    first = time.perf_counter() - t0
    runs = []
    for i in range(repeats):
        t0 = time.perf_counter()
        sweep_once(name, n_speeds, shift=1e-3 * (i + 1))
        runs.append(time.perf_counter() - t0)
    run = min(runs)
    return {"devices": len(jax.local_devices()), "n_passages": n_speeds,
            "compile_s": max(first - run, 0.0), "run_s": run, "passages_per_s": n_speeds / run,
            "traces": jb.trace_count("sweep") - before, "chunks": res.n_computed,
            "steps_mean": float(np.mean(res.n_steps)), "daf_max": float(np.nanmax(res.daf))}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--bridges", nargs="+", default=list(BRIDGES))
    parser.add_argument("--n-speeds", type=int, default=256)
    parser.add_argument("--devices", type=int, default=2)
    parser.add_argument("--worker-sweep", metavar="BRIDGE", help=argparse.SUPPRESS)
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--sweep-timeout", type=int, default=300,
                        help="seconds before a sweep subprocess counts as hung")
    report.add_arguments(parser)
    args = parser.parse_args()
    if args.report_only:
        return report.report_only("paper_case", table, args)
    repeats = args.repeats or (3 if args.quick else 10)
    if args.worker_sweep:
        print(json.dumps(bench_sweep(args.worker_sweep, args.n_speeds, 2 if args.quick else 3)))
        return
    out = report.header({"quick": args.quick, "speed_m_s": SPEED, "n_save": N_SAVE,
                         "fast_settings": FAST, "rk4_settings": RK4_FAST,
                         "reference_settings": REFERENCE, "bridges": {}})
    for name in args.bridges:
        row = bench_bridge(name, args.quick, repeats)
        for devices in (1, args.devices):
            env = dict(os.environ, JAX_PLATFORMS="cpu",
                       XLA_FLAGS=f"--xla_force_host_platform_device_count={devices}")
            argv = [sys.executable, __file__, "--worker-sweep", name, "--n-speeds",
                    str(args.n_speeds)] + (["--quick"] if args.quick else [])
            key = f"sweep_{devices}_devices"
            try:
                proc = subprocess.run(argv, env=env, capture_output=True, text=True,
                                      timeout=args.sweep_timeout)
            except subprocess.TimeoutExpired:
                row[key] = {"error": f"no result within {args.sweep_timeout} s"}
                print(f"{name}: sweep on {devices} device(s): {row[key]['error']}", flush=True)
                continue
            if proc.returncode:
                raise RuntimeError(proc.stderr[-3000:])
            row[key] = json.loads(proc.stdout.strip().splitlines()[-1])
            print(f"[{time.perf_counter() - T0:6.1f} s] {name}: sweep on {devices} device(s): "
                  f"{row[key]['passages_per_s']:.1f} passages/s", flush=True)
        scipy_total = row["numpy_scipy"]["scipy_rk45"]["run_s"] * args.n_speeds
        for devices, key in ((1, "scipy_ratio_sweep"), (args.devices,
                                                        "scipy_ratio_sweep_all_devices")):
            sweep = row[f"sweep_{devices}_devices"]
            row[key] = scipy_total / sweep["run_s"] if "run_s" in sweep else None
        out["bridges"][name] = row
    out["total_s"] = time.perf_counter() - T0
    report.publish("paper_case", out, table, args)


def table(out) -> str:
    fast, rk4 = out["fast_settings"], out.get("rk4_settings", RK4_FAST)
    quick = " Quick run (--quick)." if out["quick"] else ""
    lines = [f"{report.machine_line(out)}{quick} Fast settings: ETDRK4 (jaxbridge's loop with "
             f"exponential steps), all 20 modes dynamic, "
             f"{fast['steps_per_period']:g} steps per period of the highest vehicle/TMD/passing "
             f"frequency; RK4 row: {rk4['steps_per_period']:g} steps per period of the "
             f"highest dynamic mode, modes up to {rk4['dynamic_cutoff']:g} Hz dynamic. "
             f"{out['n_save']} saved times.", ""]
    names = list(out["bridges"])
    lines += ["| measure | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]

    row = report.table_row(lines, out["bridges"], names)

    def passage(label):
        return lambda b: f"{b['passage'][label]['run_s'] * 1e3:.1f} ms"

    row("passage length; step frequency; ETDRK4 steps",
        lambda b: f"{b['t_end_s']:.2f} s; {b['step_frequency_hz']:.1f} Hz; {b['steps']}")
    row("compile, fast passage", lambda b: f"{b['passage']['etdrk4']['compile_s']:.1f} s")
    row("**one passage, fast (ETDRK4 loop, 20 modes)**", passage("etdrk4"))
    row("RK4 loop: dynamic modes (<= 50 Hz); steps",
        lambda b: f"{b['rk4_dynamic_modes']} of 20; {b['fixed_steps']}")
    row("one passage, RK4 loop", passage("rk4"))
    row("one passage, diffrax RK4, same steps", passage("rk4-diffrax"))
    row("one passage, diffrax Tsit5 rtol 1e-6 (modes <= 50 Hz)",
        lambda b: f"{b['passage']['tsit5']['run_s'] * 1e3:.1f} ms "
                  f"({b['passage']['tsit5']['steps']} steps)")
    row("SciPy solve_ivp RK45 rtol 1e-6, same model (20 modes)",
        lambda b: f"{b['numpy_scipy']['scipy_rk45']['run_s']:.2f} s")
    row("SciPy solve_ivp RK45 rtol 1e-6, modes <= 50 Hz",
        lambda b: f"{b['numpy_scipy']['scipy_rk45_to_50hz']['run_s']:.2f} s")
    row("NumPy ETDRK4 / RK4 loops, jaxbridge's steps",
        lambda b: f"{b['numpy_scipy']['numpy_etdrk4']['run_s']:.2f} / "
                  f"{b['numpy_scipy']['numpy_rk4']['run_s']:.2f} s")
    row("**scipy_ratio_passage** (SciPy RK45 20 modes / fast)",
        lambda b: f"{b['scipy_ratio_passage']:.0f}")
    row("SciPy RK45 modes <= 50 Hz / fast", lambda b: f"{b['scipy_to_50hz_ratio_passage']:.0f}")
    row("NumPy ETDRK4 / jaxbridge ETDRK4; NumPy RK4 / jaxbridge RK4",
        lambda b: f"{b['numpy_etdrk4_ratio_passage']:.0f}; {b['numpy_rk4_ratio_passage']:.0f}")
    row("NumPy vs jaxbridge (same equations, same steps), max difference: ETDRK4 / RK4",
        lambda b: f"{b['numpy_scipy']['max_difference_numpy_etdrk4_vs_jaxbridge_etdrk4']:.1e} / "
                  f"{b['numpy_scipy']['max_difference_numpy_rk4_vs_jaxbridge_rk4']:.1e}")
    def rate(sweep):
        if "error" in sweep:
            return sweep["error"]
        return f"{sweep['passages_per_s']:.0f} passages/s (compile {sweep['compile_s']:.0f} s)"

    def ratio(value):
        return "-" if value is None else f"{value:.0f}"

    row("256-speed sweep, 1 device", lambda b: rate(b["sweep_1_devices"]))
    row("256-speed sweep, 2 host devices", lambda b: rate(b["sweep_2_devices"]))
    row("**scipy_ratio_sweep** (1 device / 2 devices)",
        lambda b: f"{ratio(b['scipy_ratio_sweep'])} / "
                  f"{ratio(b['scipy_ratio_sweep_all_devices'])}")
    row("gradient (2 TMD parameters) over forward: reverse / forward mode",
        lambda b: f"{b['gradient']['reverse_over_forward']:.2f} / "
                  f"{b['gradient']['forward_mode_over_forward']:.2f}")
    row("compile: forward / reverse / forward-mode gradient",
        lambda b: f"{b['gradient']['forward']['compile_s']:.1f} / "
                  f"{b['gradient']['reverse']['compile_s']:.1f} / "
                  f"{b['gradient']['forward_mode']['compile_s']:.1f} s")
    for label in ("etdrk4", "rk4"):
        row(f"{label} passage error: peak deflection / peak acceleration / deflection history",
            lambda b, label=label: " / ".join(
                f"{b['passage'][label]['errors'][k]:.1e}"
                for k in ("peak_deflection", "peak_acceleration", "deflection_history")))
    for name in names:
        b = out["bridges"][name]
        lines += ["", f"Accuracy against cost, {name} (reference: Tsit5 rtol 1e-10, all 20 modes "
                  f"dynamic, {b['reference']['run_s']:.1f} s; peak "
                  f"{b['reference']['peak_deflection_mm']:.4f} mm, "
                  f"{b['reference']['peak_acceleration_m_s2']:.3f} m/s^2). Errors relative.", "",
                  "| solver | dynamic modes (cutoff) | steps/period or rtol | steps | run | "
                  "peak deflection | peak acceleration | deflection history |",
                  "|---|---|---|---|---|---|---|---|"]
        for r in b["accuracy"]:
            cutoff = "all" if r["dynamic_cutoff_hz"] is None else f"{r['dynamic_cutoff_hz']:g} Hz"
            knob = r.get("steps_per_period", r.get("rtol"))
            lines.append(f"| {r['solver']} | {r['dynamic_modes']} ({cutoff}) | {knob:g} | "
                         f"{r['steps']} | {r['run_s'] * 1e3:.1f} ms | "
                         f"{r['peak_deflection']:.1e} | {r['peak_acceleration']:.1e} | "
                         f"{r['deflection_history']:.1e} |")
    lines += ["", "The fast settings at the ends of the sweep's speed range (ETDRK4's step "
              "rule, and twice its steps), against the reference at that speed. Errors "
              "relative.", "",
              "| bridge | speed | passage | steps | peak deflection | peak acceleration | "
              "deflection history |", "|---|---|---|---|---|---|---|"]
    for name in names:
        for r in out["bridges"][name]["speeds"]:
            lines.append(f"| {name} | {r['speed_m_s']:g} m/s | {r['t_end_s']:.2f} s | "
                         f"{r['steps']} | {r['peak_deflection']:.1e} | "
                         f"{r['peak_acceleration']:.1e} | {r['deflection_history']:.1e} |")
    lines += ["", f"Whole run: {out['total_s']:.0f} s."]
    return "\n".join(lines)


T0 = time.perf_counter()

if __name__ == "__main__":
    main()
