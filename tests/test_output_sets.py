"""Output sets (`jaxbridge._output_set`): runs that write one folder cannot mix. A second run on
a folder is refused at once, naming the first; a killed run leaves the folder absent or the
complete old set; `--force` replaces a set as a whole; a folder that is not a set is never
replaced; the manifest lists exactly the files present. Plus the CLI's one-line messages.

One tiny scenario throughout (`helpers.TINY_SCENARIO`, saved at 9 times): the in-process runs
share one compilation of `simulate` and one of `sweep`; the real CLI processes (a concurrency
and a kill test) compile their own.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import TINY_SCENARIO

from jaxbridge import _output_set, cli, sweeps
from jaxbridge import scenario as sc

ROOT = Path(__file__).resolve().parents[1]
TINY = TINY_SCENARIO.replace("n_save = 101", "n_save = 9")
SPEEDS_A, SPEEDS_B = "10:14:3", "12:16:3"

# A CLI process that imports jaxbridge first, says so (a "ready" file), then waits for a flag
# file before running the command: its refusal is timed from the flag, without the
# interpreter's start-up and imports (the sweep command's too: jaxbridge's own are lazy).
WAITING_CLI = """
import sys, time
from pathlib import Path
from jaxbridge import cli
import jaxbridge.cli._main, jaxbridge.scenario, jaxbridge.sweeps, jaxbridge._output_set
Path(sys.argv[1]).touch()
flag = Path(sys.argv[2])
while not flag.exists():
    time.sleep(0.005)
sys.exit(cli.main(sys.argv[3:]))
"""
CLI = "import sys; from jaxbridge import cli; sys.exit(cli.main(sys.argv[1:]))"


def _env():
    return dict(os.environ, JAX_PLATFORMS="cpu", PYTHONPATH=str(ROOT))


def _cli_process(*args, cwd):
    return subprocess.Popen([sys.executable, "-c", CLI, *map(str, args)], cwd=cwd, env=_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def _wait_for(condition, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return
        time.sleep(0.002)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")


def _files(folder: Path) -> set:
    return {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}


def _assert_complete_set(folder: Path) -> dict:
    """The folder is a jaxbridge output set whose manifest lists exactly the files present,
    each with its size and SHA-256."""
    assert _output_set.verify_output_set(folder) == [], _output_set.verify_output_set(folder)
    manifest = json.loads((folder / "manifest.json").read_text())
    assert set(manifest["files"]) == _files(folder) - {"manifest.json"}
    for name, entry in manifest["files"].items():
        assert _output_set.file_digest(folder / name) == (entry["size"], entry["sha256"])
    return manifest


def _no_leftovers(folder: Path):
    """No work folder, lock file or set renamed aside is left beside the folder."""
    left = [p.name for p in folder.parent.iterdir() if p.name.startswith(f".{folder.name}.")]
    assert left == [], left


@pytest.fixture
def tiny(tmp_path):
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


def test_a_second_run_is_refused_at_once_while_the_first_completes(tmp_path, tiny):
    """Two real CLI processes on one folder (the reproduced concurrent sweeps: speeds A, then
    speeds B with --force): the second is refused within a few seconds (timed from when it
    is ready to run, its interpreter and imports loaded), with exit 2 and one line naming the
    holder's pid and command, before it builds or compiles anything (no solver line printed),
    while the first is still running; the first finishes with a complete set of speeds A whose
    manifest lists exactly the files present with matching SHA-256. (Without the lock the
    second ran, exit 0, and could reuse the first one's chunks.)"""
    out, ready, flag = tmp_path / "S", tmp_path / "ready", tmp_path / "go"
    second = subprocess.Popen(
        [sys.executable, "-c", WAITING_CLI, str(ready), str(flag), "sweep", str(tiny),
         "--speeds", SPEEDS_B, "--out", str(out), "--force", "--quiet"],
        cwd=tmp_path, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    first = None
    try:
        _wait_for(ready.exists, 120, "the second run to load jaxbridge")
        first = _cli_process("sweep", tiny, "--speeds", SPEEDS_A, "--out", out, "--quiet",
                             cwd=tmp_path)
        _wait_for(lambda: (_output_set.holder(out) or {}).get("pid") == first.pid, 120,
                  "the first run to take the lock")
        flag.touch()
        start = time.monotonic()
        stdout, stderr = second.communicate(timeout=60)
        refused_after = time.monotonic() - start
        assert first.poll() is None  # the first still runs
        assert second.returncode == 2, stderr
        lines = stderr.strip().splitlines()
        assert len(lines) == 1, lines
        assert "is being written by another jaxbridge run" in lines[0]
        assert f"pid {first.pid}" in lines[0] and f"--speeds {SPEEDS_A}" in lines[0]
        assert "--out" in lines[0]
        assert stdout == ""  # refused before the model is built (it prints the solver first)
        assert refused_after < 5.0, refused_after
        stdout, stderr = first.communicate(timeout=300)
        assert first.returncode == 0, stderr
    finally:
        for p in (first, second):
            if p is not None and p.poll() is None:
                p.kill()
                p.wait()
    manifest = _assert_complete_set(out)
    assert set(manifest["files"]) == {"sweep.npz", "sweep.csv"} | SWEEP_FIGURES
    assert manifest["argv"][:2] == ["jaxbridge", "sweep"] and SPEEDS_A in manifest["argv"]
    np.testing.assert_array_equal(sweeps.SweepResult.load_npz(out / "sweep.npz").speeds,
                                  np.linspace(10, 14, 3))
    _no_leftovers(out)


SWEEP_FIGURES = {"daf.png", "peak_acceleration.png", "peak_deflection.png", "peak_tmd_stroke.png"}
"""The figures `sweep` writes for a scenario with a TMD."""


def _kill_once_writing(process, out: Path):
    """kill -9 `process` as soon as it has written a file: into the work folder beside `out`,
    or (as an old-style run would) into `out` itself."""
    work = _output_set.work_path(out)

    def writing():
        if process.poll() is not None:
            raise AssertionError(f"the run ended before it was killed: "
                                 f"{process.communicate()[1][-2000:]}")
        in_work = work.is_dir() and any(p.is_file() for p in work.rglob("*"))
        return in_work or (out.is_dir() and any(out.iterdir()) and not (
            out / "manifest.json").exists())

    _wait_for(writing, 300, "the run to write its first file")
    process.send_signal(signal.SIGKILL)
    process.wait()


def test_a_killed_run_leaves_nothing_or_the_complete_old_set(tmp_path, tiny, capsys):
    """kill -9 of a real `simulate` once it has written its first file leaves no target (the
    files wait in the hidden work folder, never a partial set or hidden `.state.npz.*` files
    in the target); the same command then completes. A killed `--force` rerun leaves the
    complete old set, unchanged (same manifest, every file as listed; never a new
    histories.csv beside the old run's other files); a `--force` rerun then replaces it and
    leaves nothing beside it."""
    out = tmp_path / "O"
    run = _cli_process("simulate", tiny, "--out", out, "--quiet", cwd=tmp_path)
    _kill_once_writing(run, out)
    assert not out.exists()
    assert cli.main(["simulate", str(tiny), "--out", str(out), "--quiet"]) == 0
    old = _assert_complete_set(out)
    assert set(old["files"]) == {"histories.csv", "state.npz", "summary.json",
                                 "deflection.png", "acceleration.png", "stroke.png"}
    _no_leftovers(out)

    run = _cli_process("simulate", tiny, "--out", out, "--force", "--quiet", cwd=tmp_path)
    _kill_once_writing(run, out)
    assert _assert_complete_set(out) == old
    assert cli.main(["simulate", str(tiny), "--out", str(out), "--force", "--quiet"]) == 0
    new = _assert_complete_set(out)
    assert set(new["files"]) == set(old["files"]) and new["argv"][-2:] == ["--force", "--quiet"]
    _no_leftovers(out)
    capsys.readouterr()


def test_force_with_fewer_outputs_leaves_no_stale_files(tmp_path, tiny, capsys):
    """`--force` replaces the whole set: a rerun that writes only summary.json leaves exactly
    summary.json and manifest.json (none of the previous run's CSV, NPZ and PNGs)."""
    out = tmp_path / "out"
    assert cli.main(["simulate", str(tiny), "--out", str(out), "--quiet"]) == 0
    assert len(_files(out)) == 7
    fewer = tmp_path / "fewer.toml"
    fewer.write_text(TINY.replace('[output]', '[output]\nfiles = ["json"]'))
    assert cli.main(["simulate", str(fewer), "--out", str(out), "--force", "--quiet"]) == 0
    assert _files(out) == {"summary.json", "manifest.json"}
    manifest = _assert_complete_set(out)
    assert manifest["inputs"]["options"]["value"]["files"] == ["json"]
    assert manifest["inputs"]["scenario"]["bytes"] == len(fewer.read_bytes())
    _no_leftovers(out)
    capsys.readouterr()


def test_what_is_not_a_set_is_never_replaced(tmp_path, tiny, capsys, monkeypatch):
    """A folder holding other files, or a plain file, given as --out is refused even with
    --force, at once (the run is never started: `run_scenario` would raise), naming it and
    saying to choose another --out; the user's files are untouched and nothing is left beside
    them (not written into, nor found to be a file only after the run). An empty folder is
    fine."""
    def no_work(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(sc, "run_scenario", no_work)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("keep me")
    assert cli.main(["simulate", str(tiny), "--out", str(mine), "--force"]) == 2
    line = _one_error_line(capsys)
    assert "not a jaxbridge output set" in line and "notes.txt" in line
    assert "--force" in line and "choose another --out" in line
    assert _files(mine) == {"notes.txt"} and (mine / "notes.txt").read_text() == "keep me"
    _no_leftovers(mine)

    for command in (["simulate", str(tiny)], ["sweep", str(tiny), "--speeds", "20"]):
        assert cli.main([*command, "--out", str(tiny), "--force"]) == 2
        line = _one_error_line(capsys)
        assert "is a file, not a folder" in line and "choose another --out" in line
        assert tiny.read_text() == TINY
        _no_leftovers(tiny)

    monkeypatch.undo()
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cli.main(["simulate", str(tiny), "--out", str(empty), "--quiet"]) == 0
    _assert_complete_set(empty)
    capsys.readouterr()


def test_every_command_is_refused_before_any_work_while_another_run_writes(tmp_path, tiny,
                                                                           capsys, monkeypatch):
    """While another run holds the folder's lock, `simulate` (also with --force), `sweep`,
    `optimize`, `demo` and `paper` are refused at once with exit 2 and one line naming the
    holder: the simulation is never started (`run_scenario` would raise), so it can neither
    replace the other run's files nor be refused only after the whole simulation. The folder
    and the holder's lock stay as they were."""
    def no_work(*args, **kwargs):
        raise AssertionError("the run started")

    monkeypatch.setattr(sc, "run_scenario", no_work)
    monkeypatch.setattr(sc, "build_model", no_work)
    out = tmp_path / "out"
    commands = [["simulate", str(tiny)], ["simulate", str(tiny), "--force"],
                ["sweep", str(tiny), "--speeds", "20"], ["optimize", str(tiny), "--speeds", "20"],
                ["demo"], ["paper", "--quick"]]
    with _output_set.DirectoryLock(out, call="jaxbridge simulate other.toml"):
        for command in commands:
            assert cli.main([*command, "--out", str(out)]) == 2, command
            line = _one_error_line(capsys)
            assert f"is being written by another jaxbridge run (pid {os.getpid()}" in line
            assert "'jaxbridge simulate other.toml'" in line and "another --out" in line
            assert not out.exists() and _output_set.holder(out)["pid"] == os.getpid()
    _no_leftovers(out)


def test_python_api_takes_the_same_lock_and_says_overwrite(tmp_path, tiny):
    """`write_outputs` writes a complete set; while another run holds the folder's lock it is
    refused at once (`OutputSetBusy`, a `FileExistsError`, naming the holder's pid); an earlier
    set is refused without overwrite=True, a folder of other files even with it; the messages
    name the API's `overwrite=True`, not the CLI's `--force`."""
    run = sc.run_scenario(sc.load_scenario(tiny))
    out = tmp_path / "api"
    written = sc.write_outputs(run, out, plot=False)
    assert written[-1] == out / "manifest.json"
    manifest = _assert_complete_set(out)
    assert manifest["argv"] is None and "write_outputs" in manifest["call"]
    with _output_set.DirectoryLock(out, call="another run"):
        with pytest.raises(_output_set.OutputSetBusy, match=f"pid {os.getpid()}.*another run"):
            sc.write_outputs(run, out, overwrite=True, plot=False)
    with pytest.raises(FileExistsError, match="overwrite=True") as info:
        sc.write_outputs(run, out, plot=False)
    assert "--force" not in str(info.value)
    sc.write_outputs(run, out, overwrite=True, plot=False)
    (out / "notes.txt").write_text("mine now")
    (out / "manifest.json").unlink()
    with pytest.raises(FileExistsError, match="never replaced, even with overwrite=True"):
        sc.write_outputs(run, out, overwrite=True, plot=False)
    assert (out / "notes.txt").read_text() == "mine now"


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    """One CLI sweep of speeds A (in process): its folder."""
    folder = tmp_path_factory.mktemp("swept")
    scenario = folder / "tiny.toml"
    scenario.write_text(TINY)
    out = folder / "A"
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_A, "--out", str(out),
                     "--quiet"]) == 0
    return scenario, out


def test_force_sweep_gives_the_values_of_a_fresh_sweep(tmp_path, swept, capsys):
    """After a sweep of speeds A into a folder, a --force sweep of speeds B into it gives
    exactly (bitwise) the values of a fresh sweep of B into a new folder, not A's; the set
    holds no chunks. Without --force the folder conflict names --force, not the API's
    overwrite=True."""
    scenario, a = swept
    out = tmp_path / "S"
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_A, "--out", str(out),
                     "--quiet"]) == 0
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_B, "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert "--force" in line and "overwrite" not in line
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_B, "--out", str(out), "--force",
                     "--quiet"]) == 0
    fresh = tmp_path / "fresh"
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_B, "--out", str(fresh),
                     "--quiet"]) == 0
    got, want = (sweeps.SweepResult.load_npz(p / "sweep.npz") for p in (out, fresh))
    old = sweeps.SweepResult.load_npz(a / "sweep.npz")
    np.testing.assert_array_equal(got.speeds, np.linspace(12, 16, 3))
    for name in want.data:
        np.testing.assert_array_equal(got.data[name], want.data[name], err_msg=name)
    assert not np.array_equal(got.daf, old.daf)
    assert (out / "sweep.csv").read_bytes() == (fresh / "sweep.csv").read_bytes()
    assert _files(out) == {"sweep.npz", "sweep.csv", "manifest.json"} | SWEEP_FIGURES
    _assert_complete_set(out)
    capsys.readouterr()


def test_an_interrupted_sweep_resumes_from_its_work_folder(tmp_path, swept, capsys,
                                                           monkeypatch):
    """Interrupted after its chunks are solved (while writing sweep.npz), a sweep installs
    nothing (exit 130) and keeps its finished chunks in the work folder; the same command
    then loads them instead of solving them, and its set equals the uninterrupted sweep's."""
    scenario, a = swept
    out = tmp_path / "S"

    def interrupted(self, path, overwrite=False):
        raise KeyboardInterrupt

    with monkeypatch.context() as m:
        m.setattr(sweeps.SweepResult, "to_npz", interrupted)
        assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_A, "--out", str(out),
                         "--quiet"]) == 130
    assert "the same command resumes" in capsys.readouterr().err
    assert not out.exists()
    assert list((_output_set.work_path(out) / "chunks").glob("chunk_*.npz"))
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_A, "--out", str(out),
                     "--quiet"]) == 0
    assert "resumed: 1 chunk(s) loaded from an interrupted run, 0 solved" in (
        capsys.readouterr().out)
    assert (out / "sweep.csv").read_bytes() == (a / "sweep.csv").read_bytes()
    _assert_complete_set(out)
    _no_leftovers(out)


def test_sweep_with_failed_passages_writes_its_set_and_exits_1(tmp_path, swept, capsys,
                                                               monkeypatch):
    """When some passages failed, `sweep` writes its complete set (the failures are NaN in
    it), then prints one line saying how many failed and the first one's reason, and exits
    with 1."""
    scenario, a = swept
    result = sweeps.SweepResult.load_npz(a / "sweep.npz")
    result.data["success"][1, 0, 0, 1] = False
    result.data["daf"][1, 0, 0, 1] = np.nan
    monkeypatch.setattr(sweeps, "sweep", lambda *args, **kwargs: result)
    out = tmp_path / "S"
    assert cli.main(["sweep", str(scenario), "--speeds", SPEEDS_A, "--out", str(out),
                     "--quiet"]) == 1
    line = _one_error_line(capsys)
    assert line.startswith("jaxbridge sweep: 1 of 6 passages failed (the first at 12 m/s")
    reason = result.failures()[0].get("reason", "not finite")
    assert reason in line and "sweep.npz" in line
    _assert_complete_set(out)
    assert not sweeps.SweepResult.load_npz(out / "sweep.npz").success[1, 0, 0, 1]


def _equinox_error():
    """A real runtime error raised inside JAX by `equinox.error_if` (as diffrax raises one
    when Tsit5 runs out of max_steps), with its stack header and advice."""
    import equinox as eqx
    import jax.numpy as jnp

    try:
        eqx.filter_jit(lambda x: eqx.error_if(
            x, x > 0, "The maximum number of solver steps was reached. Try increasing "
            "`max_steps`."))(jnp.ones(()))
    except RuntimeError as err:
        return err
    raise AssertionError("no error raised")


def test_a_solver_failure_is_one_line_with_its_reason_and_installs_nothing(tmp_path, tiny,
                                                                          capsys, monkeypatch):
    """A solver failure inside JAX exits with 1 and one line that keeps the reason ("maximum
    number of solver steps was reached") and drops JAX's and equinox's stack headers (the old
    line began "Above is the stack outside of JIT" and lost the reason); nothing is
    installed and nothing is left beside the folder."""
    err = _equinox_error()
    assert "Above is the stack" in str(err)  # what the CLI must strip

    def failing(*args, **kwargs):
        raise err

    monkeypatch.setattr(sc, "run_scenario", failing)
    out = tmp_path / "out"
    assert cli.main(["simulate", str(tiny), "--out", str(out)]) == 1
    line = _one_error_line(capsys)
    assert line == ("jaxbridge simulate: solver failed: The maximum number of solver steps was "
                    "reached. Try increasing `max_steps`.")
    assert not out.exists()
    _no_leftovers(out)


@pytest.mark.parametrize("speeds, words", [
    ("10:35:0", "N must be a whole number >= 1"),
    ("10:35:-2", "N must be a whole number >= 1"),
    ("0:10:3", "every speed must be a finite number > 0"),
    ("-5,20", "every speed must be a finite number > 0"),
    ("nan,20", "every speed must be a finite number > 0"),
    ("20,inf", "every speed must be a finite number > 0"),
    ("fast", "--speeds must be START:STOP:N"),
])
def test_bad_speeds_are_one_line_naming_speeds(tmp_path, tiny, capsys, speeds, words):
    """`--speeds` with N < 1, a non-positive or a non-finite speed is refused before any work
    with one line naming `--speeds` (not "zero-size array ..." for N = 0, nor the planner's
    message for the others)."""
    for command in ("sweep", "optimize"):
        assert cli.main([command, str(tiny), f"--speeds={speeds}",
                         "--out", str(tmp_path / command)]) == 2
        line = _one_error_line(capsys)
        assert "--speeds" in line and words in line, line
        assert not (tmp_path / command).exists()


def test_samples_zero_names_the_option(tmp_path, tiny, capsys):
    """`--samples 0` is refused with one line naming `--samples`, for both commands."""
    for command in ("sweep", "optimize"):
        assert cli.main([command, str(tiny), "--samples", "0", "--out",
                         str(tmp_path / command)]) == 2
        line = _one_error_line(capsys)
        assert "--samples must be a whole number >= 1, got 0" in line, line
