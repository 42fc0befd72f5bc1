"""The trial runner on Dask (sims/runner.py): atomic folders, the results table, resume,
failures recorded, kill-and-resume on a LocalCluster."""

import os
import signal
import subprocess
import sys
import time

import pytest

from attn_drake.sims.runner import (
    RESULTS_FILE,
    Trial,
    read_results,
    run_trials,
    sleep_trial,
)


def trials(n, log, seconds=0.0, fail=()):
    return [
        Trial(f"t{k}", sleep_trial, kwargs={"seconds": seconds, "fail": k in fail, "log": str(log)})
        for k in range(n)
    ]


def ran(log):
    return sorted(log.read_text().split()) if log.is_file() else []


def test_serial_run_records_failures_and_a_rerun_runs_only_them(tmp_path):
    log = tmp_path / "log.txt"
    out = tmp_path / "run"
    results = run_trials(trials(3, log, fail={1}), out, jobs=1, progress=False)
    assert [r.status for r in results] == ["ok", "error", "ok"]
    assert results[1].error == "RuntimeError: asked to fail"
    assert (out / "t0" / "done.txt").is_file() and (out / "t2" / "done.txt").is_file()
    assert "asked to fail" in (out / "t1" / "error.txt").read_text()
    assert not list(out.glob(".partial-*"))  # every stage renamed
    rows = read_results(out)
    assert [rows[i]["status"] for i in ("t0", "t1", "t2")] == ["ok", "error", "ok"]
    assert rows["t0"]["result"] == {"seconds": 0.0}
    assert ran(log) == ["t0", "t1", "t2"]
    # rerun, t1 fixed: only t1 runs; the others' results come from their rows
    again = run_trials(trials(3, log), out, jobs=1, progress=False)
    assert ran(log) == ["t0", "t1", "t1", "t2"]
    assert [r.ok for r in again] == [True, True, True]
    assert [r.skipped for r in again] == [True, False, True]
    assert read_results(out)["t1"]["status"] == "ok"  # the latest row wins
    # other arguments: another fingerprint, so the trial runs again
    changed = [Trial("t0", sleep_trial, kwargs={"seconds": 0.01, "log": str(log)})]
    run_trials(changed, out, jobs=1, progress=False)
    assert ran(log).count("t0") == 2


def test_a_rerun_with_other_code_runs_every_trial_again(tmp_path, monkeypatch):
    """The code's version is in the fingerprint: a folder of an earlier version's results
    is not read as this version's."""
    import attn_drake.sims.runner as runner

    log, out = tmp_path / "log.txt", tmp_path / "run"
    run_trials(trials(2, log), out, jobs=1, progress=False)
    assert [r.skipped for r in run_trials(trials(2, log), out, jobs=1, progress=False)] == [
        True,
        True,
    ]
    version = runner.code_version
    monkeypatch.setattr(runner, "code_version", lambda: "another version")
    again = run_trials(trials(2, log), out, jobs=1, progress=False)
    assert not any(r.skipped for r in again) and ran(log) == ["t0", "t0", "t1", "t1"]
    # the version: a hash of the package's files, the same on every call
    assert version.__wrapped__() == version() and len(version()) == 16


def test_redo_reruns_finished_trials_whose_result_asks_for_it(tmp_path):
    log = tmp_path / "log.txt"
    run_trials(trials(2, log), tmp_path / "run", jobs=1, progress=False)
    again = run_trials(trials(2, log), tmp_path / "run", jobs=1, progress=False,
                       redo=lambda result: result["seconds"] == 0.0)  # fmt: skip
    assert ran(log) == ["t0", "t0", "t1", "t1"] and not any(r.skipped for r in again)


def test_run_false_reports_the_unfinished_trials_as_missing(tmp_path):
    log = tmp_path / "log.txt"
    run_trials(trials(1, log), tmp_path / "run", jobs=1, progress=False)
    out = run_trials(trials(3, log), tmp_path / "run", jobs=1, progress=False, run=False)
    assert [r.status for r in out] == ["ok", "missing", "missing"] and ran(log) == ["t0"]


def test_torn_last_line_is_ignored_and_cut_before_the_next_row(tmp_path):
    log = tmp_path / "log.txt"
    out = tmp_path / "run"
    run_trials(trials(2, log), out, jobs=1, progress=False)
    with (out / RESULTS_FILE).open("a") as f:
        f.write("t2,abc,ok,,0.1")  # a kill while writing a row: no newline
    assert set(read_results(out)) == {"t0", "t1"}
    run_trials(trials(3, log), out, jobs=1, progress=False)
    assert ran(log) == ["t0", "t1", "t2"]
    lines = (out / RESULTS_FILE).read_text().splitlines()
    assert len(lines) == 4 and lines[-1].startswith("t2,")  # header + 3 rows


def test_local_cluster_runs_every_trial_in_order(tmp_path):
    log = tmp_path / "log.txt"
    results = run_trials(trials(4, log, fail={2}), tmp_path / "run", jobs=2, progress=False)
    assert [r.id for r in results] == ["t0", "t1", "t2", "t3"]
    assert [r.status for r in results] == ["ok", "ok", "error", "ok"]
    assert len({r.worker for r in results}) >= 1 and all(r.worker for r in results)
    assert ran(log) == ["t0", "t1", "t2", "t3"]


KILLED_RUN = """
import sys
from attn_drake.sims.runner import Trial, run_trials, sleep_trial
log, out = sys.argv[1], sys.argv[2]
ts = [Trial(f"t{k}", sleep_trial, kwargs={"seconds": 0.6, "log": log}) for k in range(8)]
run_trials(ts, out, jobs=2, progress=False)
"""


@pytest.mark.slow
def test_killed_run_resumes_with_only_the_missing_trials(tmp_path):
    log, out = tmp_path / "log.txt", tmp_path / "run"
    proc = subprocess.Popen(
        [sys.executable, "-c", KILLED_RUN, str(log), str(out)], start_new_session=True
    )
    deadline = time.monotonic() + 120
    try:
        while len(read_results(out)) < 3:
            assert proc.poll() is None, "the run ended before it was killed"
            assert time.monotonic() < deadline
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the client, its cluster and its workers
        proc.wait()
    finished = set(read_results(out))
    assert 3 <= len(finished) < 8
    before = ran(log)
    ts = [Trial(f"t{k}", sleep_trial, kwargs={"seconds": 0.6, "log": str(log)}) for k in range(8)]
    results = run_trials(ts, out, jobs=2, progress=False)
    assert all(r.ok for r in results)
    rerun = ran(log)
    for k in before:
        rerun.remove(k)
    assert sorted(rerun) == sorted(set(f"t{k}" for k in range(8)) - finished)
    assert [r.skipped for r in results] == [f"t{k}" in finished for k in range(8)]
    assert all((out / f"t{k}" / "done.txt").is_file() for k in range(8))
    assert not list(out.glob(".partial-*"))  # the killed run's stages removed


def test_bad_arguments():
    with pytest.raises(ValueError, match="unique"):
        run_trials([Trial("a", sleep_trial), Trial("a", sleep_trial)], "/tmp/x", jobs=1)
    with pytest.raises(ValueError, match="jobs"):
        run_trials([], "/tmp/x", jobs=0)
