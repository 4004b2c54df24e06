"""Batched sweeps near the hardware, on the source paper's case (B2, B5; two HS20-44 trucks, 20
modes, one TMD, ETDRK4 at the fast settings of `paper_case.py`):

    python benchmarks/sweep_throughput.py            # B2 and B5, 5-10 min on 2 CPU cores
    python benchmarks/sweep_throughput.py --gpu      # adds the accelerator mode
    python benchmarks/sweep_throughput.py --report-only

Measures, per bridge: a loop of single passages (one compiled passage, 16 speeds in a Python
loop), a 256-speed `jb.sweep` on one device and on two host devices (fresh processes, with
XLA's default threading and with one thread per device), the compile times of a passage and of
the sweep, the sweep's agreement with single passages at the same steps, a roofline (the flops
and bytes of one step counted from the shapes, the achieved rate, and the machine's measured
f64 matmul peak and copy bandwidth in the same run), and a profile of the sweep's compiled
chunk by phase (the loops' named scopes, from XLA's HLO dump and JAX's profiler trace).

`--gpu` runs the sweep the way it runs on an accelerator (the chunk from the device's free
memory, no cap on passages per device) on the default backend for 256 and 65536 speeds; on a
machine without one it runs that path on the CPU for 256 speeds and checks it against the CPU
path.

Writes the key "sweep_throughput" of `benchmarks/results.json` and its README section.
"""

import argparse
import collections
import glob
import gzip
import json
import re
import sys
import tempfile
import time
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import report
from paper_case import FAST, FREE, SPEED_RANGE, paper_system

import jaxbridge as jb

KEY = "sweep_throughput"
BRIDGES = ("B2", "B5")
LOOP_SPEEDS = 16
# One thread per device: no threads inside an operation, and a pool of one thread a device.
ONE_THREAD = "--xla_cpu_multi_thread_eigen=false intra_op_parallelism_threads={devices}"
# The loops' named scopes (`jax.named_scope` in jaxbridge's fixed-step loops and sweep chunk),
# in the order a profile attributes an operation to the first that its name holds.
PHASES = (("measures", "measures"), ("divergence_guard", "divergence guard"),
          ("initial_state", "initial state"), ("known_motion", "known motion"),
          ("forcing", "forcing (4 stages)"), ("observe", "observe at saved times"),
          ("steps", "step combinations"), ("while/body", "interval bookkeeping"))


def case(name):
    """(bridge, template system, sweep arguments) of the paper's side-by-side case."""
    bridge, system, _ = paper_system(name)
    ps = jb.studies.PaperSettings()
    kwargs = dict(tmds=[jb.studies.paper_tmd(bridge, ps)], road=system.road,
                  settings=jb.SolverSettings(**FAST), free_vibration=FREE, progress=False)
    return bridge, system, jb.studies.paper_fleets(ps)["side_by_side"], kwargs


def speeds(n, shift=0.0):
    return np.linspace(*SPEED_RANGE, n) + shift


def run_sweep(name, n, shift=0.0, **options):
    bridge, _, fleet, kwargs = case(name)
    return jb.sweep(bridge, fleet, speeds=speeds(n, shift), **kwargs, **options)


def timed_sweep(name, n, repeats=3, **options):
    """Compile and best run time of an n-speed sweep (the inputs built before the clock)."""
    bridge, _, fleet, kwargs = case(name)
    before = jb.trace_count("sweep")
    t0 = time.perf_counter()
    res = jb.sweep(bridge, fleet, speeds=speeds(n), **kwargs, **options)
    first = time.perf_counter() - t0
    runs = []
    for i in range(repeats):
        t0 = time.perf_counter()
        jb.sweep(bridge, fleet, speeds=speeds(n, 1e-3 * (i + 1)), **kwargs, **options)
        runs.append(time.perf_counter() - t0)
    run = min(runs)
    return res, {"devices": len(jax.local_devices()), "n_passages": n, "run_s": run,
                 "compile_s": max(first - run, 0.0), "passages_per_s": n / run,
                 "traces": jb.trace_count("sweep") - before, "chunks": res.n_computed,
                 "steps_mean": float(np.mean(res.n_steps))}


def passage_loop(name, repeats=3):
    """A loop of single passages: one compiled passage (the sweep's settings), 16 speeds."""
    bridge, system, _, kwargs = case(name)
    settings = kwargs["settings"]
    mid = jnp.array([[float(bridge.span) / 2, 0.0]])

    @eqx.filter_jit
    def one(speed, t_end, n_steps):
        p = jb.solve_passage(system, jb.Sample(speed=speed), settings, t_end=t_end,
                             n_steps=n_steps, max_n_steps=2048, throw=False)
        return jb.measures(p.result, p.t_exit, mid)

    vs = speeds(LOOP_SPEEDS)
    ends = [jb.crossing_time(jb.passage_system(system, jb.Sample(speed=v))) + FREE for v in vs]
    steps = [settings.fixed_steps(system, te, speed=v) for v, te in zip(vs, ends)]
    t0 = time.perf_counter()
    jax.block_until_ready(one(vs[0], ends[0], steps[0]))
    first = time.perf_counter() - t0

    def loop():
        return [one(v, te, n) for v, te, n in zip(vs, ends, steps)]

    run = report.best_of(lambda: loop(), repeats) / LOOP_SPEEDS
    values = {k: np.array([np.asarray(m[k]) for m in loop()]) for k in
              ("peak_deflection", "peak_acceleration", "daf")}
    return {"compile_s": max(first - run, 0.0), "run_s": run, "passages_per_s": 1 / run,
            "speeds": vs.tolist()}, values


def agreement(name, loop_values):
    """Largest relative difference between the sweep's measures and single passages."""
    res = run_sweep(name, LOOP_SPEEDS)
    out = {}
    for k, sweep_name in (("peak_deflection", "peak_deflection"),
                          ("peak_acceleration", "peak_acceleration"), ("daf", "daf")):
        a = np.asarray(res.data[sweep_name]).reshape(LOOP_SPEEDS)
        b = loop_values[k].reshape(LOOP_SPEEDS)
        out[k] = float(np.max(np.abs(a - b) / np.abs(b)))
    return out


def step_counts(system, batch):
    """(flops, bytes) of one ETDRK4 step of one passage in a chunk of `batch` passages a
    device, counted from the shapes: four evaluations of the forcing, the exponential
    combinations, the known motion at two new stage times and the observation at a saved time
    (one step per save interval here). Bytes: each operation's operands read and results
    written once, in float64; the fleet's operators, shared by the chunk, once per chunk."""
    m = system.bridge.n_modes
    v, a = system.fleet.static_load.shape
    d = system.fleet.mass_inverse.shape[1]
    k = system.tmds.n_tmds
    c, vd = v * a, v * d
    n_state = 2 * (m + vd + k)
    forcing_flops = (2 * 3 * c * m          # phi q, phi q_dot, dphi q
                     + 2 * 2 * c * vd       # the tyre tops (block-diagonal map)
                     + 2 * (2 * vd + c) * vd + 2 * vd * vd  # vehicles, then M^-1
                     + 2 * c * m            # the modal force
                     + 6 * k * m + 12 * c + 4 * m)
    forcing_bytes = 8 * (4 * c * m          # phi and dphi read twice
                         + (2 * c * vd + (2 * vd + c) * vd + vd * vd) / batch  # shared
                         + 3 * n_state + 8 * c)
    combine_flops = 10 * (6 * m + 2 * (vd + k))     # ten 2x2 applications and sums
    combine_bytes = 8 * 10 * 3 * n_state
    known_flops = 2 * c * (2 * 2 * 4 * m + 40)      # two stage times: shapes and slopes
    known_bytes = 8 * 2 * c * (2 * 4 * m + 2 * m + 8)
    flops = 5 * forcing_flops + combine_flops + known_flops  # 4 stages and the observation
    nbytes = 5 * forcing_bytes + combine_bytes + known_bytes
    return flops, nbytes


def machine_peaks(repeats=3):
    """The machine's f64 matmul rate (2048^3, all threads) and copy bandwidth (256 MiB)."""
    n = 2048
    a = jnp.asarray(np.random.default_rng(0).standard_normal((n, n)))
    mm = jax.jit(lambda x: x @ x)
    jax.block_until_ready(mm(a))
    matmul = report.best_of(lambda: mm(a), repeats)
    # NumPy into a buffer allocated once: a fresh XLA output would time its page faults too.
    src, dst = np.ones(32 * 2**20), np.empty(32 * 2**20)  # 256 MiB of float64 each
    np.multiply(src, 1.0, out=dst)
    t_copy = min(_timed(lambda: np.multiply(src, 1.0, out=dst)) for _ in range(repeats))
    return {"matmul_gflop_s": 2 * n**3 / matmul / 1e9,
            "copy_gb_s": 2 * src.nbytes / t_copy / 1e9}


def _timed(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def profile_phases(name, n, directory):
    """Thunk time by phase of the sweep's compiled chunk (`PHASES`), from the HLO dump in
    `directory`/hlo (which names each operation's scopes; XLA_FLAGS must ask for it before JAX
    starts) and the profiler trace of a second, compiled sweep."""
    dump = Path(directory) / "hlo"
    res = run_sweep(name, n)  # compiles (and dumps) the chunk
    trace = Path(directory) / "trace"
    jax.profiler.start_trace(str(trace), create_perfetto_trace=True)
    t0 = time.perf_counter()
    run_sweep(name, n, shift=1e-3)
    wall = time.perf_counter() - t0
    jax.profiler.stop_trace()
    names = {}
    for path in glob.glob(str(dump / "*_run_chunk*after_optimizations.txt")):
        for line in Path(path).read_text().splitlines():
            match = re.match(r"\s*(?:ROOT )?%(\S+) = .*?op_name=\"([^\"]*)\"", line)
            if match:
                names[match.group(1)] = match.group(2)
    events = json.load(gzip.open(sorted(glob.glob(str(trace / "**/*.trace.json.gz"),
                                                  recursive=True))[-1]))
    events = events["traceEvents"] if isinstance(events, dict) else events
    phase_us = collections.Counter()
    n_kernels = 0
    for e in events:
        if e.get("ph") != "X" or e["name"] not in names:
            continue
        n_kernels += 1
        op = names[e["name"]]
        label = next((lab for scope, lab in PHASES if scope in op), "results after the loop")
        phase_us[label] += e.get("dur", 0)
    total = sum(phase_us.values())
    steps = float(np.max(res.n_steps))  # a chunk runs to its longest passage
    return {"n_passages": n, "chunks": res.n_computed, "sweep_wall_s": wall,
            "kernel_s": total / 1e6, "kernels": n_kernels,
            "kernels_per_step": n_kernels / (res.n_computed * steps),
            "phases_s": {k: v / 1e6 for k, v in phase_us.most_common()}}


def worker(args):
    if args.worker == "sweep":
        _, out = timed_sweep(args.bridge, args.n_speeds)
        print(json.dumps(out))
    elif args.worker == "profile":
        print(json.dumps(profile_phases(args.bridge, args.n_speeds, args.dump)))


def gpu_mode(name, counts):
    """The accelerator path: the chunk from the device's free memory, no per-device cap."""
    rows = []
    device = jax.devices()[0]
    for n in counts:
        res, row = timed_sweep(name, n, repeats=2, devices=jax.devices(),
                               max_chunk_per_device=None)
        rows.append({**row, "platform": device.platform, "device_kind": device.device_kind,
                     "chunk_size": int(np.ceil(n / res.n_computed))})
        print(f"{name}: {device.platform} sweep of {n}: {row['passages_per_s']:.0f} passages/s",
              flush=True)
    cpu = run_sweep(name, counts[0], devices=jax.devices("cpu")).data
    acc = run_sweep(name, counts[0], devices=jax.devices(), max_chunk_per_device=None).data
    rows.append({"check_against_cpu_path": float(max(
        np.nanmax(np.abs(acc[k] - cpu[k]) / np.abs(cpu[k])) for k in
        ("peak_deflection", "peak_acceleration", "daf")))})
    return rows


def bench(name, args, log):
    bridge, system, _, kwargs = case(name)
    out = {"modes": bridge.n_modes, "shape": {
        "vehicles": system.fleet.static_load.shape[0], "contacts": system.fleet.static_load.size,
        "vehicle_dofs": system.fleet.mass_inverse.shape[0] * system.fleet.mass_inverse.shape[1],
        "tmds": system.tmds.n_tmds}}
    out["loop"], values = passage_loop(name)
    log(f"loop of single passages: {out['loop']['run_s'] * 1e3:.1f} ms a passage, compile "
        f"{out['loop']['compile_s']:.1f} s")
    out["agreement"] = agreement(name, values)
    log(f"sweep vs single passages: {out['agreement']}")
    for label, flags in (("default", ""), ("one_thread", ONE_THREAD)):
        for devices in (1, args.devices):
            row = report.subprocess_json(__file__, ["--worker", "sweep", "--bridge", name,
                                                    "--n-speeds", str(args.n_speeds)],
                                         devices=devices, timeout=900,
                                         xla_flags=flags.format(devices=devices))
            out[f"sweep_{label}_{devices}"] = row
            log(f"sweep {label} threads, {devices} device(s): {row['passages_per_s']:.0f} "
                f"passages/s (compile {row['compile_s']:.1f} s)")
    batch = out["sweep_default_1"]["n_passages"] // out["sweep_default_1"]["chunks"]
    flops, nbytes = step_counts(system, batch)
    out["step_flops"], out["step_bytes"], out["chunk_per_device"] = flops, nbytes, batch
    with tempfile.TemporaryDirectory() as tmp:
        out["profile"] = report.subprocess_json(
            __file__, ["--worker", "profile", "--bridge", name, "--n-speeds", "64", "--dump",
                       tmp], timeout=900,
            xla_flags=f"--xla_dump_to={tmp}/hlo --xla_dump_hlo_as_text "
                      "--xla_dump_hlo_module_re=.*run_chunk.*")
    log(f"profile: {out['profile']['phases_s']}")
    if args.gpu:
        out["gpu"] = gpu_mode(name, [args.n_speeds] if jax.devices()[0].platform == "cpu"
                              else [256, 65536])
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--bridges", nargs="+", default=list(BRIDGES))
    parser.add_argument("--n-speeds", type=int, default=256)
    parser.add_argument("--devices", type=int, default=2)
    parser.add_argument("--gpu", action="store_true")
    parser.add_argument("--worker", choices=("sweep", "profile"), help=argparse.SUPPRESS)
    parser.add_argument("--bridge", help=argparse.SUPPRESS)
    parser.add_argument("--dump", help=argparse.SUPPRESS)
    report.add_arguments(parser)
    args = parser.parse_args()
    if args.report_only:
        return report.report_only(KEY, table, args)
    if args.worker:
        return worker(args)
    t0 = time.perf_counter()
    out = report.header({"n_speeds": args.n_speeds, "fast_settings": FAST,
                         "peaks": machine_peaks(), "bridges": {}})
    print(f"peaks: {out['peaks']}", flush=True)
    for name in args.bridges:
        def log(msg, name=name):
            print(f"[{time.perf_counter() - t0:6.1f} s] {name}: {msg}", flush=True)

        out["bridges"][name] = bench(name, args, log)
    out["total_s"] = time.perf_counter() - t0
    report.publish(KEY, out, table, args)


def table(out) -> str:
    peaks = out["peaks"]
    names = list(out["bridges"])
    n = out["n_speeds"]
    lines = [f"{report.machine_line(out)} ETDRK4 fast settings (every mode dynamic, 12 steps "
             f"per period of the trucks' highest frequency, at least one step per save "
             f"interval: 500 steps). Measured peaks in the same run: f64 matmul "
             f"{peaks['matmul_gflop_s']:.0f} Gflop/s, copy {peaks['copy_gb_s']:.0f} GB/s.", "",
             "| measure | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]

    row = report.table_row(lines, out["bridges"], names)

    def rate(key):
        return lambda b: f"{b[key]['passages_per_s']:.0f}/s"

    row("loop of single passages (one compiled passage)",
        lambda b: f"{b['loop']['passages_per_s']:.0f}/s ({b['loop']['run_s'] * 1e3:.1f} ms)")
    row(f"**{n}-speed sweep, 1 device** (XLA's default threads)", rate("sweep_default_1"))
    row(f"{n}-speed sweep, 2 host devices", rate("sweep_default_2"))
    row(f"{n}-speed sweep, 1 device / 2 devices, one thread per device",
        lambda b: f"{b['sweep_one_thread_1']['passages_per_s']:.0f} / "
                  f"{b['sweep_one_thread_2']['passages_per_s']:.0f}/s")
    def pps(b, key):
        return b[key]["passages_per_s"]

    row("**sweep over loop** (1 device)",
        lambda b: f"{pps(b, 'sweep_default_1') / pps(b, 'loop'):.1f}x")
    row("**2 devices over 1** (default; one thread per device)",
        lambda b: f"{pps(b, 'sweep_default_2') / pps(b, 'sweep_default_1'):.2f}x; "
                  f"{pps(b, 'sweep_one_thread_2') / pps(b, 'sweep_one_thread_1'):.2f}x")
    row("**compile: sweep / passage**",
        lambda b: f"{b['sweep_default_1']['compile_s']:.1f} / {b['loop']['compile_s']:.1f} s "
                  f"({b['sweep_default_1']['compile_s'] / b['loop']['compile_s']:.2f}x)")
    row("sweep vs single passages: peak deflection / acceleration / DAF",
        lambda b: " / ".join(f"{b['agreement'][k]:.0e}" for k in
                             ("peak_deflection", "peak_acceleration", "daf")))
    row("one step of one passage: flops; bytes (from the shapes; shared operators once a chunk)",
        lambda b: f"{b['step_flops'] / 1e3:.1f} k; {b['step_bytes'] / 1e3:.0f} kB")

    def achieved(b):
        s = b["sweep_default_1"]
        rate_ = b["step_flops"] * s["steps_mean"] * s["n_passages"] / s["run_s"]
        return (f"{rate_ / 1e9:.2f} Gflop/s = {100 * rate_ / 1e9 / peaks['matmul_gflop_s']:.1f} % "
                f"of the matmul peak")
    row("**achieved flop rate** (1-device sweep)", achieved)

    def bound(b):
        intensity = b["step_flops"] / b["step_bytes"]
        return (f"{intensity:.2f} flop/byte: bound "
                f"{min(peaks['matmul_gflop_s'], intensity * peaks['copy_gb_s']):.0f} Gflop/s")
    row("arithmetic intensity; memory roofline (DRAM copy bandwidth x intensity)", bound)
    lines += ["", "Where a chunk's time goes (profile of a 64-speed sweep, one device: XLA "
              "thunk time by the loops' named scopes; the rest of the wall time is Python, "
              "planning and transfers):", "",
              "| phase | " + " | ".join(names) + " |", "|---|" + "---|" * len(names)]
    labels = [lab for _, lab in PHASES] + ["results after the loop"]
    for lab in labels:
        def share(b, lab=lab):
            return 100 * b["profile"]["phases_s"].get(lab, 0.0) / b["profile"]["kernel_s"]

        row(lab, lambda b, share=share: f"{share(b):.0f} %")
    row("kernels / wall", lambda b: f"{b['profile']['kernel_s']:.2f} / "
                                    f"{b['profile']['sweep_wall_s']:.2f} s")
    row("XLA kernels run per step of a chunk; mean time per kernel",
        lambda b: f"{b['profile']['kernels_per_step']:.0f}; "
                  f"{1e6 * b['profile']['kernel_s'] / b['profile']['kernels']:.1f} us"
        if "kernels" in b["profile"] else "-")
    if any("gpu" in out["bridges"][k] for k in names):
        lines += ["", "Accelerator mode (`--gpu`):", ""]
        for k in names:
            for r in out["bridges"][k].get("gpu", []):
                if "check_against_cpu_path" in r:
                    lines.append(f"- {k}: against the CPU path, largest relative difference "
                                 f"{r['check_against_cpu_path']:.0e}")
                else:
                    lines.append(f"- {k}: {r['platform']} ({r['device_kind']}), {r['n_passages']}"
                                 f" speeds in chunks of {r['chunk_size']}: "
                                 f"{r['passages_per_s']:.0f} passages/s")
    lines += ["", f"Whole run: {out['total_s']:.0f} s."]
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
