"""Sweeps: one compiled vmapped function over speeds x road samples x starts x TMD designs,
chunked, sharded over devices, resumable from disk.

One small model throughout (3-mode beam, quarter car, RK4 with 1000 steps, 101 saved times, a
16-harmonic class B road on a 38 mm entrance step) so that every sweep here shares one
compilation: 2 speeds x 2 road samples x 2 starts x 2 designs = 16 passages in chunks of 3 (the
last chunk holds one passage and is padded).
"""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from helpers import YY_EI, YY_MASS_PER_LENGTH, YY_SPAN, YY_SPRING, YY_VEHICLE_MASS

import jaxbridge as jb
from jaxbridge import sweeps
from jaxbridge._system import solve_spd

ROOT = Path(__file__).resolve().parents[1]
MID = YY_SPAN / 2
N_STEPS, N_SAVE = 1000, 101
SETTINGS = jb.SolverSettings("rk4", n_save=N_SAVE, n_steps=N_STEPS)
# One line on the centreline, independent: the profile the quarter cars of these tests read
# (its samples lift the wheel off after the step).
ROAD_OPTIONS = {"n_harmonics": 16, "lanes": (0.0,), "coherence": "independent"}
SPEEDS = np.array([15.0, 27.0])
STARTS = np.array([0.0, -4.0])  # fleet shifts [m]
CHUNK = 3
STEP = jb.FaultingStep(height=0.0381, length=0.3)  # entrance step, under the roughness


def beam(ei=YY_EI):
    return jb.SimplySupportedBeam(YY_SPAN, ei, YY_MASS_PER_LENGTH, 0.02, n_modes=3)


def car(mass=YY_VEHICLE_MASS):
    return jb.QuarterCar(mass=mass, stiffness=YY_SPRING, damping=2e4)


def designs(freq_factor=1.0, zeta=0.08):
    b = beam()
    f1, mm = float(b.frequencies[0]), float(b.modal_masses[0])
    return [[], [jb.TMD(0.02 * mm, freq_factor * f1 / 1.02, zeta, MID)]]


def run_sweep(**overrides):
    options = dict(speeds=SPEEDS, road_class="B", road_keys=2, road_options=ROAD_OPTIONS,
                   starts=STARTS, tmd_designs=designs(), settings=SETTINGS, chunk_size=CHUNK,
                   free_vibration=0.5, road=STEP)
    bridge = overrides.pop("bridge", beam())
    vehicles = overrides.pop("vehicles", [car()])
    options.update(overrides)
    return jb.sweep(bridge, vehicles, **options)


TWO_DEVICE_CODE = """
import sys
sys.path[:0] = [{root!r}, {tests!r}]
import jax
assert len(jax.devices()) == 2, jax.devices()
import test_sweep as t
res = t.run_sweep(chunk_size=4)
res.to_npz({out!r})
"""


class TwoDeviceRun:
    """The same sweep in a fresh process with two CPU devices (the XLA flag must be set before
    JAX starts)."""

    def __init__(self, folder):
        self.out, self.proc = folder / "two.npz", None

    def start(self):
        if self.proc is None:
            code = TWO_DEVICE_CODE.format(root=str(ROOT), tests=str(ROOT / "tests"),
                                          out=str(self.out))
            env = dict(os.environ, XLA_FLAGS="--xla_force_host_platform_device_count=2",
                       JAX_PLATFORMS="cpu")
            self.proc = subprocess.Popen([sys.executable, "-c", code], env=env, cwd=ROOT,
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                         text=True)
        return self

    def wait(self):
        _, stderr = self.start().proc.communicate(timeout=300)
        assert self.proc.returncode == 0, stderr[-3000:]
        return sweeps.SweepResult.load_npz(self.out)

    def stop(self):
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()


@pytest.fixture(scope="module")
def two_device_run(tmp_path_factory):
    run = TwoDeviceRun(tmp_path_factory.mktemp("two_devices"))
    yield run
    run.stop()


@pytest.fixture(scope="module")
def base(two_device_run):
    # Without pytest-xdist, start the two-device process before compiling here, so that the
    # two compilations overlap on two cores (with xdist the other worker keeps the cores busy
    # and this worker may never run the two-device test).
    if "PYTEST_XDIST_WORKER" not in os.environ:
        two_device_run.start()
    return run_sweep()


def assert_results_equal(a, b, rtol=0.0):
    assert a.shape == b.shape and set(a.data) == set(b.data)
    for name in a.data:
        if rtol:
            np.testing.assert_allclose(a.data[name], b.data[name], rtol=rtol, atol=1e-300,
                                       err_msg=name)
        else:
            np.testing.assert_array_equal(a.data[name], b.data[name], err_msg=name)
    for name in a.coords:
        np.testing.assert_array_equal(a.coords[name], b.coords[name], err_msg=name)


def passage_measures(res, with_tmd):
    """The sweep's measures of one passage at mid-span, by hand from its `Result`'s fine record
    (every step; RMS by the trapezoid rule over time)."""
    keep = np.asarray(res.fine_mask)
    t = np.asarray(res.fine_t)[keep]
    acc = np.asarray(res.fine_acceleration(MID))[keep]
    w = np.asarray(res.fine_deflection(MID))[keep]
    return {
        "peak_deflection": np.max(w),
        "peak_acceleration": np.max(np.abs(acc)),
        "rms_acceleration": np.sqrt(np.trapezoid(acc**2, t) / (t[-1] - t[0])),
        "daf": float(res.dynamic_amplification(MID)),
        "peak_tmd_stroke": np.max(np.abs(np.asarray(res.tmd_stroke))) if with_tmd else 0.0,
        "separation_time": np.asarray(res.separation_time()),
    }


def test_sweep_matches_loop_of_simulate(base):
    """Every passage of the vmapped, chunked sweep equals `jb.simulate` run one at a time with
    the same speed, road key, start, TMDs and t_end (rtol 1e-10; measured <= 3e-15 relative):
    peak deflection and acceleration, RMS acceleration, DAF, TMD stroke, separation time."""
    assert base.shape == (2, 2, 2, 2)
    assert base.axes == ("speed", "sample", "start", "design")
    assert base.n_computed == 6 and base.n_loaded == 0  # 16 passages in chunks of 3
    assert base.success.all()
    keys = base.coords["sample_key"]
    for (i, j, k, d) in np.ndindex(*base.shape):
        speed, t_end = SPEEDS[i], float(base.t_end[i, j, k, d])
        crossing = (YY_SPAN - STARTS[k]) / speed
        assert t_end == pytest.approx(crossing + 0.5, rel=1e-14)
        road = STEP + jb.HarmonicRoad.iso8608("B", jax.random.wrap_key_data(keys[j]),
                                              **ROAD_OPTIONS)
        res = jb.simulate(beam(), [jb.place(car(), start=STARTS[k])], speed=speed,
                          tmds=designs()[d], max_tmds=1, road=road, t_end=t_end,
                          solver="rk4", n_steps=N_STEPS, n_save=N_SAVE)
        expected = passage_measures(res, with_tmd=bool(d))
        expected["num_steps"] = N_STEPS
        for name, value in expected.items():
            got = base.data[name][i, j, k, d]
            np.testing.assert_allclose(np.squeeze(got), np.squeeze(value), rtol=1e-10,
                                       atol=1e-300, err_msg=f"{name} at {(i, j, k, d)}")
    # The sweep saw a rough road with a step and a TMD: the responses differ across samples
    # and designs, and the wheel left the road after the step (starting 4 m before it).
    assert base.separation_time[1, :, 1].any() and not base.separation_time[:, :, 0].any()
    assert np.ptp(base.daf[0, :, 0, 0, 0]) > 1e-3
    assert np.ptp(base.peak_tmd_stroke[..., 1, 0]) > 0
    assert not base.peak_tmd_stroke[:, :, :, 0].any()


def test_no_recompilation_when_values_change(base, capsys):
    """New speeds, road keys, starts, TMD values, bridge stiffness and vehicle mass reuse the
    one compilation (the sweep's chunk function and the passage solver are not traced again).
    The progress bar (forced on) reports chunks and passages per second on stderr; left to
    itself it stays off when stderr is no terminal."""
    sweeps, solves = jb.trace_count("sweep"), jb.trace_count("passage")
    changed = run_sweep(speeds=SPEEDS + 3.0, seed=7, starts=STARTS - 1.0,
                        tmd_designs=designs(1.05, 0.05), bridge=beam(YY_EI * 1.1),
                        vehicles=[car(6000.0)], progress=True)
    err = capsys.readouterr().err
    assert "6/6" in err and "chunk 5 solved" in err and "passages/s" in err
    assert jb.trace_count("sweep") == sweeps and jb.trace_count("passage") == solves
    assert changed.success.all()
    assert not np.allclose(changed.daf, base.daf)
    run_sweep(speeds=SPEEDS + 3.0)  # no terminal: the default progress bar stays off
    assert capsys.readouterr().err == ""


def test_chunk_padding_and_memory_budget_sizing(base):
    """The chunk size comes from the memory budget over the per-passage estimate, in
    multiples of the device count, capped for small sweeps; the estimate covers what a
    passage's `Result` holds. 16 passages in chunks of 3: the last chunk is padded by
    repeating its passage and the padding is dropped."""
    template = jb.build_system(beam(), [car()], 20.0, designs()[1])
    per = sweeps.passage_bytes(template, SETTINGS, n_points=1, n_steps=N_STEPS)
    road = STEP + jb.HarmonicRoad.iso8608("B", jax.random.key(0), **ROAD_OPTIONS)
    res = jb.simulate(beam(), [car()], speed=20.0, tmds=designs()[1], max_tmds=1, road=road,
                      t_end=1.0, solver="rk4", n_steps=N_STEPS, n_save=N_SAVE)  # as the loop
    held = sum(x.nbytes for x in jax.tree.leaves(res))
    assert held <= per <= 4 * held, (held, per)
    assert sweeps.chunk_size_for(10 * per + 1, per) == 10
    assert sweeps.chunk_size_for(10 * per + 1, per, n_devices=4) == 8
    assert sweeps.chunk_size_for(per // 2, per, n_devices=2) == 2  # at least one per device
    assert sweeps.chunk_size_for(1000 * per, per, n_devices=2, n_passages=11) == 16
    assert sweeps.chunk_size_for(1000 * per, per, n_passages=1) == 1
    with pytest.raises(ValueError, match="memory_budget"):
        sweeps.chunk_size_for(0, per)

    plan = sweeps.plan_sweep(template, speeds=np.linspace(10, 30, 100), settings=SETTINGS,
                             memory_budget=int(7.5 * per), n_devices=2)
    assert plan.chunk_size == 6 and plan.n_chunks == 17 and plan.passage_bytes == per
    last = plan.chunk_params(16)
    assert last["speed"].shape[0] == 6
    np.testing.assert_array_equal(last["speed"][4:], plan.params["speed"][[99, 99]])
    with pytest.raises(ValueError, match="multiple of the device count"):
        sweeps.plan_sweep(template, speeds=[10.0], settings=SETTINGS, chunk_size=3,
                          n_devices=2)
    assert base.data["daf"].reshape(16, -1).shape[0] == 16


def test_cpu_chunk_cap():
    """The CPU cap on passages per device is a power of two from 8 to 64, from the step
    working set: the small beam case gets 64, a tiny cache the floor 8, and more modes never a
    larger cap."""
    template = jb.build_system(beam(), [car()], 20.0)
    assert sweeps.cpu_chunk_cap(template) == 64
    assert sweeps.cpu_chunk_cap(template, cache_bytes=1) == 8
    caps = [sweeps.cpu_chunk_cap(jb.build_system(
        jb.SimplySupportedBeam(YY_SPAN, YY_EI, YY_MASS_PER_LENGTH, 0.02, n_modes=n), [car()] * 4,
        20.0)) for n in (3, 30, 300)]
    assert caps == sorted(caps, reverse=True) and caps[-1] < 64


def test_accelerator_chunking_matches_the_cpu_path(base):
    """What a sweep does differently on an accelerator (the chunk from the devices' free
    memory, no CPU cap on passages per device) run here on the CPU: the same 16 passages in one
    chunk instead of chunks of 3 agree with the CPU path to 1e-12 (the passages are independent
    members of a batch, so the chunking must not change them)."""
    gib = 2**30
    stats = [{"bytes_limit": 16 * gib, "bytes_in_use": gib},
             {"bytes_limit": 16 * gib, "bytes_in_use": 3 * gib}]
    assert sweeps.device_memory_budget([None, None], stats=stats) == 2 * int(0.5 * 13 * gib)
    assert sweeps.device_memory_budget(jax.devices()) is None  # CPU: no device memory
    assert sweeps.device_memory_budget([None], stats=[None]) is None
    budget = sweeps.device_memory_budget([None], stats=[{"bytes_limit": 80 * gib}])
    res = run_sweep(chunk_size=None, memory_budget=budget, max_chunk_per_device=None)
    assert res.n_computed == 1 and base.n_computed == 6
    assert_results_equal(res, base, rtol=1e-12)


def test_rk4_step_counts_per_passage():
    """Without `n_steps`, each passage takes what `SolverSettings.fixed_steps` gives for its own
    duration (a multiple of the save intervals)."""
    settings = jb.SolverSettings("rk4", n_save=101)
    t_end = np.array([0.9, 1.7, 3.3])
    got = settings.fixed_steps(beam(), t_end)
    assert got.tolist() == [settings.fixed_steps(beam(), t) for t in t_end]


def test_etdrk4_sweep_takes_each_passage_s_own_steps():
    """With ETDRK4 each passage's step count follows the step rule for its own speed,
    duration and design (here the design's 50 Hz TMD sets it: 20 steps per period over each
    passage), and every measure of the sweep equals the single passage `jb.simulate` solves
    with the same speed, TMD and t_end (same step count; peaks, RMS, DAF, TMD stroke and
    separation time to rtol 1e-12; measured <= 4e-14 relative, in the TMD stroke)."""
    settings = jb.SolverSettings("etdrk4", n_save=N_SAVE)
    speeds = np.array([15.0, 60.0])
    tmd_designs = [[jb.TMD(100.0, 50.0, 0.05, MID)]]
    res = jb.sweep(beam(), [car()], speeds=speeds, tmd_designs=tmd_designs,
                   settings=settings, free_vibration=0.5, progress=False)
    assert res.success.all()
    steps = res.n_steps.ravel()
    expected = np.ceil(20 * 50.0 * res.t_end.ravel() / (N_SAVE - 1)) * (N_SAVE - 1)
    np.testing.assert_array_equal(steps, expected)
    for i, speed in enumerate(speeds):
        system = jb.build_system(beam(), [car()], speed, tmd_designs[0])
        t_end = float(res.t_end.ravel()[i])
        assert steps[i] == settings.fixed_steps(system, t_end)
        one = jb.simulate(beam(), [car()], speed=speed, tmds=tmd_designs[0], t_end=t_end,
                          settings=settings)
        assert int(one.num_steps) == steps[i] == res.num_steps.ravel()[i]
        for name, value in passage_measures(one, with_tmd=True).items():
            np.testing.assert_allclose(np.squeeze(res.data[name][i, 0, 0, 0]),
                                       np.squeeze(value), rtol=1e-12, atol=1e-300,
                                       err_msg=f"{name} at speed {speed}")


def test_resume_after_interruption(base, tmp_path):
    """Interrupted after 2 of 6 chunks (a callback raising), the sweep resumes from disk: the
    2 finished chunks are loaded, not recomputed (not passed to the callback again, files
    untouched) and the result is bitwise equal to the uninterrupted sweep. A different sweep
    in the same directory is refused."""
    folder = tmp_path / "sweep"
    seen = []

    class Interrupted(Exception):
        pass

    def interrupt(index, n_chunks, chunk):
        seen.append(index)
        if len(seen) == 2:
            raise Interrupted

    with pytest.raises(Interrupted):
        run_sweep(directory=folder, callback=interrupt)
    done = sorted(p.name for p in folder.glob("chunk_*.npz"))
    assert done == ["chunk_00000.npz", "chunk_00001.npz"]
    stamps = {name: (folder / name).stat().st_mtime_ns for name in done}

    resumed_seen = []
    resumed = run_sweep(directory=folder, callback=lambda i, n, c: resumed_seen.append(i))
    assert resumed_seen == [2, 3, 4, 5]
    assert resumed.n_loaded == 2 and resumed.n_computed == 4
    assert {name: (folder / name).stat().st_mtime_ns for name in done} == stamps
    assert_results_equal(resumed, base)
    assert_results_equal(sweeps.load_sweep(folder), base)
    # A finished sweep resumes by loading everything.
    again = run_sweep(directory=folder)
    assert again.n_computed == 0 and again.n_loaded == 6
    with pytest.raises(ValueError, match="holds another sweep"):
        run_sweep(directory=folder, speeds=SPEEDS + 1.0)
    assert not list(folder.glob(".*"))  # no temporary files left behind


def test_chunks_of_another_sweep_are_not_reused(base, tmp_path):
    """A chunk file of another sweep (other speeds, the same row count: as a sweep running in
    the same directory at the same time leaves it) is solved again, not loaded: the result is
    bitwise the sweep's own (a store checking row counts only would load the other sweep's
    values), and `load_sweep` counts such a chunk as missing. While another run holds
    the directory's lock, a sweep into it is refused at once, naming the holder."""
    from jaxbridge import _output_set

    folder, other = tmp_path / "mine", tmp_path / "other"
    run_sweep(directory=folder)
    run_sweep(directory=other, speeds=SPEEDS + 1.0)
    foreign = (other / "chunk_00002.npz").read_bytes()
    (folder / "chunk_00002.npz").write_bytes(foreign)
    with pytest.raises(FileNotFoundError, match=r"chunks \[2\] of 6"):
        sweeps.load_sweep(folder)
    again = run_sweep(directory=folder)
    assert again.n_computed == 1 and again.n_loaded == 5
    assert_results_equal(again, base)
    assert (folder / "chunk_00002.npz").read_bytes() != foreign
    assert_results_equal(sweeps.load_sweep(folder), base)

    with _output_set.DirectoryLock(folder, call="another sweep"):
        with pytest.raises(_output_set.OutputSetBusy,
                           match=f"in use by another jaxbridge run \\(pid {os.getpid()}"):
            run_sweep(directory=folder)
    assert run_sweep(directory=folder).n_loaded == 6  # the lock went with its holder
    assert not _output_set.lock_path(folder).exists()


def test_process_slices_partition_the_chunks(base, tmp_path):
    """`chunks_for_process` deals the chunks out to processes (as after
    `jax.distributed.initialize()`); two processes sweeping their slices into one directory
    give the single-process result."""
    for n_chunks, count in [(6, 2), (7, 3), (2, 4), (0, 2)]:
        slices = [list(sweeps.chunks_for_process(n_chunks, i, count)) for i in range(count)]
        assert sorted(sum(slices, [])) == list(range(n_chunks))
        assert max(map(len, slices)) - min(map(len, slices)) <= 1
    with pytest.raises(ValueError, match="process_index"):
        sweeps.chunks_for_process(4, 2, 2)
    with pytest.raises(ValueError, match="directory"):
        run_sweep(process_index=0, process_count=2)
    first = run_sweep(directory=tmp_path, process_index=0, process_count=2)
    assert first is None  # process 1's chunks are not there yet
    assert sorted(p.name for p in tmp_path.glob("chunk_*")) == [
        "chunk_00000.npz", "chunk_00002.npz", "chunk_00004.npz"]
    second = run_sweep(directory=tmp_path, process_index=1, process_count=2)
    assert second.n_computed == 3 and second.n_loaded == 3
    assert_results_equal(second, base)


def test_two_host_devices_in_a_subprocess(base, two_device_run):
    """With XLA_FLAGS=--xla_force_host_platform_device_count=2 (set before JAX is imported, so
    in a fresh process) each chunk (of 4) is sharded over two CPU devices; the results equal
    the single-device sweep in chunks of 3 (rtol 1e-12; measured differences up to 2.4e-15
    m/s^2 in peak acceleration, 7e-16 in DAF: the vmapped batches differ in size, 2 per device
    against 3, so rounding may differ)."""
    two = two_device_run.wait()
    assert_results_equal(two, base, rtol=1e-12)


def test_failed_passages_are_reported_not_swallowed():
    """A TMD of twice the first mode's modal mass at 160 Hz passes the step check on its own
    (|lambda h| <= 2.5 on a fixed base, inside RK4's region) but couples with the deck into a
    mode outside it, so those passages diverge: they get success=False, a status saying why
    and NaN measures, the others are untouched; the sweep warns with a summary, or raises. (A
    TMD at 2 kHz is refused while planning: `tests/test_divergence.py`.)"""
    bad = designs()
    bad[1] = [jb.TMD(2 * float(beam().modal_masses[0]), 160.0, 0.05, MID)]
    with pytest.raises(ValueError, match="stability region for design 1's TMD 1"):
        run_sweep(tmd_designs=[[], [jb.TMD(500.0, 2000.0, 0.05, MID)]])
    with pytest.warns(sweeps.SweepWarning, match="8 of 16 passages failed: .*not finite"):
        res = run_sweep(tmd_designs=bad)
    assert res.success[..., 0].all() and not res.success[..., 1].any()
    assert np.isnan(res.daf[..., 1, :]).all() and np.isfinite(res.daf[..., 0, :]).all()
    failures = res.failures()
    assert len(failures) == 8 and {f["design"] for f in failures} == {1}
    assert {f["reason"] for f in failures} <= {jb.failure_reason(1), jb.failure_reason(4)}
    assert (res.data["status"][..., 1] > 0).all() and (res.data["status"][..., 0] == 0).all()
    with pytest.raises(sweeps.SweepError, match="8 of 16 passages failed"):
        run_sweep(tmd_designs=bad, on_failure="raise")


def test_npz_and_csv_are_complete(base, tmp_path):
    """NPZ round-trips every coordinate and measure; the CSV has one row per passage with the
    coordinates and every measure, whose values parse back exactly."""
    path = base.to_npz(tmp_path / "sweep.npz")
    back = sweeps.SweepResult.load_npz(path)
    assert_results_equal(back, base)
    assert back.dims == base.dims
    with pytest.raises(FileExistsError):
        base.to_npz(path)

    base.to_csv(tmp_path / "sweep.csv")
    with open(tmp_path / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 16
    columns = list(rows[0])
    for name in ("speed_m_s", "vehicle1_start_m", "tmd1_frequency_hz", "point1_daf",
                 "point1_peak_acceleration_m_s2", "point1_rms_acceleration_m_s2",
                 "tmd1_peak_stroke_m", "vehicle1_contact1_separation_time_s",
                 "num_steps", "success", "t_end_s", "n_steps"):
        assert name in columns, name
    for n, (i, j, k, d) in enumerate(np.ndindex(*base.shape)):
        row = rows[n]
        # Samples, starts and designs are numbered from 1 (docs/outputs.md).
        assert (int(row["sample"]), int(row["start"]), int(row["design"])) == (j + 1, k + 1,
                                                                               d + 1)
        assert float(row["speed_m_s"]) == SPEEDS[i]
        assert float(row["vehicle1_start_m"]) == STARTS[k]
        assert float(row["point1_daf"]) == base.daf[i, j, k, d, 0]
        assert float(row["point1_peak_deflection_m"]) == base.peak_deflection[i, j, k, d, 0]
        assert row["success"] == "1"


def test_daf_curve_is_one_call(base):
    """`SweepResult.daf_curve` reduces over road samples and starts; `daf_curve(...)` runs the
    sweep and returns the curve in one call (same compilation)."""
    speeds, daf = base.daf_curve(design=1)
    np.testing.assert_array_equal(speeds, SPEEDS)
    np.testing.assert_allclose(daf, base.daf[:, :, :, 1, 0].reshape(2, -1).mean(axis=1),
                               rtol=1e-15)
    _, envelope = base.daf_curve(design=1, reduce="max")
    assert (envelope >= daf).all()
    before = jb.trace_count("sweep")
    speeds2, daf2 = sweeps.daf_curve(
        beam(), [car()], SPEEDS, design=1, road_class="B", road_keys=2,
        road_options=ROAD_OPTIONS, starts=STARTS, tmd_designs=designs(), settings=SETTINGS,
        chunk_size=CHUNK, free_vibration=0.5, road=STEP)
    np.testing.assert_array_equal(daf2, daf)
    assert jb.trace_count("sweep") == before
    with pytest.raises(ValueError, match="reduce"):
        base.daf_curve(reduce="median")


def test_input_errors_name_the_argument():
    template = jb.build_system(beam(), [car()], 20.0)
    with pytest.raises(ValueError, match="speeds"):
        sweeps.plan_sweep(template, speeds=[10.0, -1.0], settings=SETTINGS)
    with pytest.raises(ValueError, match="starts"):
        sweeps.plan_sweep(template, speeds=[10.0], settings=SETTINGS, starts=np.zeros((2, 3)))
    with pytest.raises(ValueError, match="road_class"):
        sweeps.plan_sweep(template, speeds=[10.0], settings=SETTINGS, road_keys=3)
    with pytest.raises(ValueError, match="max_steps"):
        sweeps.plan_sweep(template, speeds=[0.01], settings=jb.SolverSettings("rk4"))
    with pytest.raises(ValueError, match="on_failure"):
        run_sweep(on_failure="maybe")
    plan = sweeps.plan_sweep(template, speeds=[10.0, 20.0], settings=SETTINGS)
    assert json.dumps(plan.shape) == "[2, 1, 1, 1]"


@pytest.mark.slow
def test_adaptive_tsit5_sweep_matches_simulate():
    """Tsit5 under vmap: each passage keeps its own step sequence (the loop runs to the
    slowest), so the sweep equals `simulate` to rounding (rtol 1e-9)."""
    settings = jb.SolverSettings("tsit5", n_save=N_SAVE, rtol=1e-8, atol=1e-11)
    res = jb.sweep(beam(), [car()], speeds=SPEEDS, tmd_designs=designs()[1:],
                       settings=settings, free_vibration=0.5, road=STEP)
    assert res.success.all()
    for i, speed in enumerate(SPEEDS):
        one = jb.simulate(beam(), [car()], speed=speed, tmds=designs()[1], road=STEP,
                          t_end=float(res.t_end[i, 0, 0, 0]), settings=settings)
        np.testing.assert_allclose(res.daf[i, 0, 0, 0, 0],
                                   float(one.dynamic_amplification(MID)), rtol=1e-9)
        np.testing.assert_allclose(res.peak_acceleration[i, 0, 0, 0, 0],
                                   np.abs(np.asarray(one.acceleration(MID))).max(), rtol=1e-9)
        assert res.num_steps[i, 0, 0, 0] == int(one.num_steps)


def test_no_lapack_kernel_in_a_passage():
    """A passage lowers with no LAPACK call: vmapped over a chunk, `jnp.linalg.solve` in the
    static initial state would become jaxlib's batched LAPACK LU, which waits on the CPU thread
    pool that the computations of several host devices occupy (a sweep over 2 CPU host devices
    stalls). The elimination used instead (`solve_spd`) matches `numpy.linalg.solve` to 1e-12
    on a badly scaled SPD matrix (the static system mixes N/m of the deck and N m/rad of
    trucks)."""
    system = jb.build_system(beam(), [car()], 20.0, designs()[1])
    settings = jb.SolverSettings("rk4", n_save=11, n_steps=100)
    hlo = eqx.filter_jit(lambda s: jb.solve_system(s, 1.0, settings).q).lower(system).as_text()
    assert "lapack" not in hlo.lower()
    rng = np.random.default_rng(0)
    m = rng.normal(size=(40, 40))
    scale = np.diag(10 ** rng.uniform(0, 9, 40))
    a = scale @ (m @ m.T + 40 * np.eye(40)) @ scale
    b = rng.normal(size=40)
    x = np.asarray(solve_spd(jnp.asarray(a), jnp.asarray(b)))
    ref = np.linalg.solve(a, b)
    assert np.abs(x - ref).max() <= 1e-12 * np.abs(ref).max()
