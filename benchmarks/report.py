"""The one writer of the benchmark records, shared by every script in `benchmarks/`.

Each script owns one key of `benchmarks/results.json` ("run", "paper_case", "passage",
"design", "railway") and one section of `benchmarks/README.md`, the text between
`<!-- begin: KEY -->` and `<!-- end: KEY -->`. Writing one script's record leaves every other
key and section as it is, so the scripts can be rerun one at a time. Both files are written
atomically (a temporary file beside the target, renamed over it), so an interrupted run never
leaves half a record.

`--report-only` (see `add_arguments`) rebuilds a script's README section from its recorded key
without timing anything: the tables can change form while the recorded numbers stay.

Timing: `best_of` is the minimum over repeats of `jax.block_until_ready(fn())` (the CPUs are
shared, so the minimum is the steadiest figure); compile time is the first call minus the best
later one (`first_and_best`).
"""

import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results.json"
README = HERE / "README.md"


# ---------------------------------------------------------------------------------------------
# Workers
# ---------------------------------------------------------------------------------------------


def subprocess_json(script, argv, devices=1, timeout=600, xla_flags=""):
    """Runs `script` with `argv` in a fresh Python on `devices` host devices (the XLA flag must
    be set before JAX starts), with `xla_flags` added, and returns the JSON object its last
    stdout line prints."""
    env = dict(os.environ, JAX_PLATFORMS="cpu")
    flags = f"{env.get('XLA_FLAGS', '')} {xla_flags}"
    env["XLA_FLAGS"] = f"{flags} --xla_force_host_platform_device_count={devices}".strip()
    proc = subprocess.run([sys.executable, str(Path(script).resolve()), *argv], env=env,
                          capture_output=True, text=True, timeout=timeout)
    if proc.returncode:
        raise RuntimeError(f"worker {argv} failed:\n{proc.stderr[-3000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------------------------------------
# What ran where
# ---------------------------------------------------------------------------------------------


def machine() -> dict:
    """CPU model, core count, JAX platform and device count, and the 1-minute load average."""
    import jax

    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    device = jax.devices()[0]
    return {"cpu": cpu, "cores": os.cpu_count(), "platform": device.platform,
            "device_kind": device.device_kind, "devices": len(jax.devices()),
            "load_average_1min_at_start": os.getloadavg()[0]}


def versions() -> dict:
    """Versions of Python and of every package the benchmarks time or compare against."""
    import diffrax
    import equinox as eqx
    import jax
    import jaxlib
    import numpy as np
    import scipy

    import jaxbridge as jb

    return {"python": platform.python_version(), "jax": jax.__version__,
            "jaxlib": jaxlib.__version__, "diffrax": diffrax.__version__,
            "equinox": eqx.__version__, "numpy": np.__version__, "scipy": scipy.__version__,
            "jaxbridge": jb.__version__}


def header(record: dict) -> dict:
    """The fields every record starts with: machine, date and versions."""
    return {"machine": machine(), "date": time.strftime("%Y-%m-%d %H:%M"),
            "versions": versions(), **record}


def machine_line(record: dict) -> str:
    """One sentence naming the machine, date and versions of a record (older records may lack
    some fields)."""
    m, v = record.get("machine", {}), record.get("versions", {})
    if isinstance(m, str):  # a record that stored the machine as one string
        where = m
    else:
        where = f"{m.get('cpu', 'unknown CPU')}, {m.get('cores', '?')} cores"
        if m.get("platform") not in (None, "cpu"):
            where += f", {m.get('device_kind', m['platform'])}"
        if "load_average_1min_at_start" in m:
            where += f" (load average {m['load_average_1min_at_start']:.1f} at start)"
    names = ("python", "jax", "jaxlib", "diffrax", "equinox", "numpy", "scipy", "jaxbridge")
    if not v:
        v = {k: record[k] for k in names if k in record}
    pretty = {"python": "Python", "numpy": "NumPy", "scipy": "SciPy"}
    soft = ", ".join(f"{pretty.get(k, k)} {v[k]}" for k in names if k in v)
    return f"Machine: {where}. Date {record.get('date', 'not recorded')}. {soft}."


# ---------------------------------------------------------------------------------------------
# Timing
# ---------------------------------------------------------------------------------------------


def best_of(fn, repeats: int) -> float:
    """Minimum wall time [s] over `repeats` calls of `jax.block_until_ready(fn())`."""
    import jax

    times = []
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        jax.block_until_ready(fn())
        times.append(time.perf_counter() - t0)
    return min(times)


def first_and_best(fn, repeats: int) -> tuple[float, float]:
    """(compile time, best run time) [s]: the first call minus the best of `repeats` more."""
    import jax

    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    first = time.perf_counter() - t0
    run = best_of(fn, repeats)
    return max(first - run, 0.0), run


def table_row(lines: list, columns: dict, names) -> "callable":
    """`row(label, fn)`: appends to `lines` the markdown row `| label | fn(columns[name]) |
    ...` over `names` (a table with one column per bridge or case)."""
    def row(label, fn):
        lines.append(f"| {label} | " + " | ".join(fn(columns[k]) for k in names) + " |")

    return row


# ---------------------------------------------------------------------------------------------
# Writing: one key of results.json, one section of README.md
# ---------------------------------------------------------------------------------------------


def _write_atomic(path: Path, text: str) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def markers(key: str) -> tuple[str, str]:
    return f"<!-- begin: {key} -->", f"<!-- end: {key} -->"


def load(key: str, path: Path = RESULTS) -> dict | None:
    """The recorded `key` of results.json, or None when there is none."""
    path = Path(path)
    if not path.exists():
        return None
    return json.loads(path.read_text()).get(key)


def save(key: str, record: dict, path: Path = RESULTS) -> None:
    """Replaces `key` of results.json by `record`, keeping the other keys."""
    path = Path(path)
    results = json.loads(path.read_text()) if path.exists() else {}
    results[key] = record
    _write_atomic(path, json.dumps(results, indent=2) + "\n")


def write_section(key: str, text: str, path: Path = README) -> None:
    """Replaces the README section of `key` (between its markers) by `text`; a missing
    section is appended at the end."""
    path = Path(path)
    begin, end = markers(key)
    readme = path.read_text() if path.exists() else "# Benchmarks\n"
    block = f"{begin}\n{text.strip()}\n{end}"
    pattern = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pattern.search(readme):
        readme = pattern.sub(lambda _: block, readme, count=1)
    else:
        readme = readme.rstrip("\n") + f"\n\n{block}\n"
    _write_atomic(path, readme)


def add_arguments(parser) -> None:
    """`--out`, `--readme` and `--report-only`, the same in every script."""
    parser.add_argument("--out", default=str(RESULTS),
                        help="results file whose key this script replaces (default: "
                             "benchmarks/results.json)")
    parser.add_argument("--readme", default=str(README),
                        help="README whose section this script replaces (default: "
                             "benchmarks/README.md)")
    parser.add_argument("--report-only", action="store_true",
                        help="time nothing: rebuild this script's README section from its "
                             "recorded results")


def publish(key: str, record: dict, table, args) -> None:
    """Saves `record` as `key` of `args.out` and writes `table(record)` as the README section."""
    save(key, record, Path(args.out))
    write_section(key, table(record), Path(args.readme))
    print(f"wrote the key {key!r} of {args.out} and its section of {args.readme}")


def report_only(key: str, table, args) -> None:
    """Rebuilds the README section of `key` from `args.out` (`--report-only`)."""
    record = load(key, Path(args.out))
    if record is None:
        text = (f"No results recorded yet: run `python benchmarks/{key}.py` to fill this "
                f"section.")
    else:
        text = table(record)
    write_section(key, text, Path(args.readme))
    print(f"rebuilt the section {key!r} of {args.readme} from {args.out}")
