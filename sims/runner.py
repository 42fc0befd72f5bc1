"""One runner for batches, experiments and campaigns: trials on Dask distributed.

    results = run_trials(trials, out_dir, jobs=None, scheduler=None)

A `Trial` is a pure function of its arguments (scenario, seeds) and an id that names its
folder. Where it runs:

- `scheduler="tcp://host:port"`: on that existing Dask cluster (its workers must have
  attn-drake installed and see `out_dir`: a shared file system);
- else `jobs=1`: in this process, one after the other (no cluster: debuggers, Ctrl-C and
  profilers work as in a plain run);
- else a `LocalCluster` of `jobs` worker processes, one thread each (default: one per core,
  `os.cpu_count()`), started and stopped by the call.

What is written, and when (so that a killed run loses at most the trials that were running):

1. A staged trial (the default) runs into `out_dir/.partial-<id>-<random>/`; when it returns,
   the folder is renamed to `out_dir/<id>/` in one `os.replace` (an earlier folder of that id
   is removed first). An unstaged trial (`staged=False`, e.g. a campaign episode that manages
   its own folder) is called without one.
2. Then the client, the only writer, appends the trial's row to `out_dir/results.csv` in one
   `write` of a whole line, flushed and fsynced: the row is the commit record. A folder
   without a row (a kill between 1 and 2) is run again; a killed run's stages of the trials
   about to run are removed first (so one runner at a time per `out_dir`).

Results table: CSV, not Parquet. A row is appended per finished trial, which CSV does in one
write while a Parquet file is immutable (an append rewrites it or adds a part file per row);
CSV needs no pyarrow/pandas in the workers, and any tool reads it. Columns `RESULT_COLUMNS`:
the id, a fingerprint (hash of the code's version, the function's name and arguments),
status `ok` / `error`,
the error (type: message; the traceback goes to `<id>/error.txt` for staged trials), wall
time, worker, UTC time, and the trial's returned dict as JSON. A last line without its
newline (a kill while writing) is ignored, and the latest row of an id wins.

A rerun resumes: a trial whose latest row is `ok` with the same fingerprint is skipped and
its result read from the row; one that failed, has another fingerprint or no row runs (again).
The code's version (`code_version`: a hash of every file of the attn_drake packages, models
and scenarios included) is in the fingerprint, so a rerun after the code changed runs every
trial again instead of reading results of other code (an out folder of an earlier session
once passed its old episodes off as a new campaign's).
A trial that raises, or whose worker dies (Dask's KilledWorker), is recorded as `error` and
the run goes on. Progress: a tqdm bar over trials with the ETA (on stderr; `progress=False`
for none), counting skipped trials at once.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import importlib.util
import io
import json
import os
import shutil
import socket
import sys
import tempfile
import time
import traceback
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

RESULTS_FILE = "results.csv"
RESULT_COLUMNS = (
    "id", "fingerprint", "status", "error", "wall_s", "worker", "finished_utc", "result",
)  # fmt: skip
OK, ERROR, MISSING = "ok", "error", "missing"


_PACKAGES = ("attn_drake", "attn_drake.systems", "attn_drake.diagrams", "attn_drake.sims",
             "attn_drake.models")  # fmt: skip


@functools.cache
def code_version() -> str:
    """A hash of every file (path and bytes, `__pycache__` left out) under the folders of
    `_PACKAGES` as imported: what a trial's result depends on besides its arguments."""
    digest = hashlib.sha256()
    for name in _PACKAGES:
        spec = importlib.util.find_spec(name)
        for root in spec.submodule_search_locations or ():
            for folder, dirs, files in os.walk(root, followlinks=True):
                dirs[:] = sorted(d for d in dirs if d != "__pycache__")
                for f in sorted(files):
                    path = Path(folder, f)
                    digest.update(f"{name}/{path.relative_to(root)}".encode())
                    digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


@dataclass(frozen=True)
class Trial:
    """One unit of work: `fn(folder, *args, **kwargs)` (staged) or `fn(*args, **kwargs)`
    returns a JSON-serialisable dict. `fn` must be importable by the workers (a module-level
    function); `id` is unique in a run and a valid folder name."""

    id: str
    fn: Callable[..., dict]
    args: tuple = ()
    kwargs: dict = field(default_factory=dict)
    staged: bool = True

    @property
    def fingerprint(self) -> str:
        what = [code_version(), f"{self.fn.__module__}.{self.fn.__qualname__}", self.staged,
                self.args, sorted(self.kwargs.items())]  # fmt: skip
        text = json.dumps(what, default=str, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass
class TrialResult:
    """A trial's outcome: `value` is the dict `fn` returned (None for an error)."""

    id: str
    status: str
    value: dict | None = None
    error: str = ""
    wall_s: float = 0.0
    worker: str = ""
    skipped: bool = False  # read from an earlier run's row, not run now

    @property
    def ok(self) -> bool:
        return self.status == OK


def execute(trial: Trial, out_dir: str) -> TrialResult:
    """Runs one trial where it is called (a worker): stages, renames, never raises."""
    out = Path(out_dir)
    start = time.perf_counter()
    worker = f"{socket.gethostname()}:{os.getpid()}"
    stage = None
    try:
        if trial.staged:
            out.mkdir(parents=True, exist_ok=True)
            stage = Path(tempfile.mkdtemp(prefix=f".partial-{trial.id}-", dir=out))
            value = trial.fn(stage, *trial.args, **trial.kwargs)
            final = out / trial.id
            if final.exists():
                shutil.rmtree(final)
            os.replace(stage, final)
        else:
            value = trial.fn(*trial.args, **trial.kwargs)
        json.dumps(value)  # a result that cannot be stored is the trial's error, here
        return TrialResult(trial.id, OK, value, "", time.perf_counter() - start, worker)
    except Exception as error:  # noqa: BLE001  (any failure is a result, recorded)
        text = traceback.format_exc()
        if stage is not None:
            final = out / trial.id
            shutil.rmtree(final, ignore_errors=True)
            with (stage / "error.txt").open("a") as f:  # after the run's own error.txt
                f.write(text)
            os.replace(stage, final)
        message = f"{type(error).__name__}: {error}"
        return TrialResult(trial.id, ERROR, None, message, time.perf_counter() - start, worker)


def read_results(out_dir: Path) -> dict[str, dict]:
    """The latest row of every id in `out_dir/results.csv` (empty if none); the result JSON
    decoded; a torn last line ignored."""
    path = Path(out_dir) / RESULTS_FILE
    if not path.is_file():
        return {}
    text = path.read_text()
    if text and not text.endswith("\n"):
        text = text[: text.rfind("\n") + 1]
    rows: dict[str, dict] = {}
    for row in csv.DictReader(io.StringIO(text)):
        if None in row or any(row.get(c) is None for c in RESULT_COLUMNS):
            continue  # a malformed line
        try:
            row["result"] = json.loads(row["result"]) if row["result"] else None
        except json.JSONDecodeError:
            continue
        rows[row["id"]] = row
    return rows


def _append(path: Path, result: TrialResult, fingerprint: str) -> None:
    """One whole line in one write, flushed and fsynced (the header first if new)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    new = not path.is_file() or path.stat().st_size == 0
    if not new:  # a torn last line from a kill: cut it so the new row starts a line
        with path.open("rb") as f:
            f.seek(-1, os.SEEK_END)
            torn = f.read(1) != b"\n"
        if torn:
            data = path.read_bytes()
            path.write_bytes(data[: data.rfind(b"\n") + 1])
    if new:
        writer.writerow(RESULT_COLUMNS)
    writer.writerow([
        result.id, fingerprint, result.status, result.error, f"{result.wall_s:.3f}",
        result.worker, datetime.now(UTC).isoformat(timespec="seconds"),
        "" if result.value is None else json.dumps(result.value, separators=(",", ":")),
    ])  # fmt: skip
    fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
    try:
        os.write(fd, buffer.getvalue().encode())
        os.fsync(fd)
    finally:
        os.close(fd)


def _bar(total: int, enabled: bool, desc: str):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, unit="trial", desc=desc, file=sys.stderr, smoothing=0.1)


def run_trials(
    trials: Iterable[Trial],
    out_dir: Path,
    jobs: int | None = None,
    scheduler: str | None = None,
    progress: bool = True,
    desc: str = "trials",
    on_result: Callable[[TrialResult], None] | None = None,
    redo: Callable[[dict], bool] | None = None,
    run: bool = True,
) -> list[TrialResult]:
    """Runs the trials not finished yet (module docstring); returns every trial's result in
    the order given. `on_result` is called in the client as each one is known (skipped ones
    first). `redo(result)` true makes a finished trial run again (e.g. a campaign episode
    whose function caught its own error and returned it as a result). With `run` False
    nothing runs: the trials not finished come back with status `missing` (tables from what a
    killed or unfinished run has so far)."""
    trials = list(trials)
    ids = [t.id for t in trials]
    if len(set(ids)) != len(ids):
        raise ValueError("run_trials: trial ids must be unique")
    if jobs is not None and jobs < 1:
        raise ValueError(f"run_trials: jobs must be >= 1, got {jobs}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    table = out / RESULTS_FILE
    done = read_results(out)
    results: dict[str, TrialResult] = {}
    todo = []
    for t in trials:
        row = done.get(t.id)
        finished = row and row["status"] == OK and row["fingerprint"] == t.fingerprint
        if finished and not (redo is not None and redo(row["result"] or {})):
            results[t.id] = TrialResult(
                t.id, OK, row["result"], "", float(row["wall_s"]), row["worker"], skipped=True
            )
        else:
            todo.append(t)
    if not run:
        for t in todo:
            results[t.id] = TrialResult(t.id, MISSING, None, "not run yet")
        todo = []
    bar = _bar(len(trials), progress, desc)
    if bar is not None:
        bar.update(len(trials) - len(todo))
    for r in results.values():
        if on_result:
            on_result(r)

    def finished(trial: Trial, result: TrialResult) -> None:
        _append(table, result, trial.fingerprint)
        results[trial.id] = result
        if bar is not None:
            bar.update(1)
            if not result.ok:
                bar.write(f"attn-drake: trial {trial.id} failed: {result.error}")
        if on_result:
            on_result(result)

    for t in todo:  # stages of a killed run of these trials (one runner per folder)
        for stale in out.glob(f".partial-{t.id}-*"):
            shutil.rmtree(stale, ignore_errors=True)
    try:
        if todo and scheduler is None and jobs == 1:
            for t in todo:
                finished(t, execute(t, str(out)))
        elif todo:
            _run_on_dask(todo, out, jobs, scheduler, finished)
    finally:
        if bar is not None:
            bar.close()
    return [results[i] for i in ids]


def _run_on_dask(todo: list[Trial], out: Path, jobs, scheduler, finished) -> None:
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler is None:
        workers = jobs or os.cpu_count() or 1
        cluster = LocalCluster(
            n_workers=min(workers, len(todo)),
            threads_per_worker=1,  # Drake simulations hold the GIL: one trial per process
            processes=True,
            dashboard_address=":0",  # a free port: several runs may share a machine
            memory_limit=0,
            silence_logs=40,  # ERROR: the workers' own messages would break the bar
        )
    client = Client(cluster) if cluster is not None else Client(scheduler)
    try:
        futures = {
            client.submit(execute, t, str(out), key=f"trial-{t.id}-{t.fingerprint}",
                          pure=False): t
            for t in todo
        }  # fmt: skip
        for future in as_completed(futures):
            trial = futures[future]
            try:
                result = future.result()
            except Exception as error:  # noqa: BLE001  (a worker died: KilledWorker etc.)
                result = TrialResult(trial.id, ERROR, None, f"{type(error).__name__}: {error}")
            finished(trial, result)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def sleep_trial(folder: Path, seconds: float = 0.0, fail: bool = False, log: str = "") -> dict:
    """A trivial trial for checking a cluster or the runner itself: appends its folder's
    name to the file `log` (if given), sleeps, writes `done.txt`, returns the seconds;
    raises with `fail`."""
    if log:
        with open(log, "a") as f:
            f.write(Path(folder).name.split("-")[1] + "\n")
    time.sleep(seconds)
    if fail:
        raise RuntimeError("asked to fail")
    (Path(folder) / "done.txt").write_text(f"{seconds}\n")
    return {"seconds": seconds}
