"""A batch on Dask (issue 18): failures are rows, timeouts are cancelled, a rerun resumes, a
dead worker's case runs once more, and bad input stops the command before any work."""

from __future__ import annotations

import io
import json
import logging
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

import pandas as pd

import quadblock.batching
from canonical import PLATE_WITH_HOLE
from quadblock.batching import (
    RESULTS_CSV,
    RESULTS_PARQUET,
    STARTED_TOPIC,
    BatchProgress,
    Case,
    CaseRow,
    batch,
    collect_cases,
    finished_row,
    open_client,
    report_path,
    run_case,
)
from quadblock.cli.batch import BatchBar
from quadblock.cli.main import main
from quadblock.errors import InputError

#: Coarse enough that a case takes a fraction of a second: these tests are about the batch.
SIZE = 0.5


def _rectangle(path: Path, width: float) -> Path:
    path.write_text(json.dumps({"outer": [[0, 0], [width, 0], [width, 1], [0, 1]]}))
    return path


def _bad(path: Path) -> Path:
    path.write_text(json.dumps({"outer": [[0, 0], [1, 0], [2, 0]]}))  # no area
    return path


@pytest.fixture(scope="module")
def client():
    """A local cluster of 2 worker processes with nannies, as ``quadblock batch`` starts."""
    with open_client(workers=2) as client:
        yield client


def test_twenty_cases_with_two_bad_inputs_give_18_meshes_and_2_error_rows(client, tmp_path):
    files = [_rectangle(tmp_path / f"r{k:02d}.json", 1 + k / 4) for k in range(18)]
    files += [_bad(tmp_path / "flat.json"), tmp_path / "broken.json"]
    files[-1].write_text("{not json")
    out = tmp_path / "out"
    table = batch(files, outdir=out, method="ma", size=SIZE, formats=("vtu", "msh"), client=client)
    assert len(table) == 20
    assert (table.status == "ok").sum() == 18
    failed = table[table.status != "ok"]
    assert list(failed.case) == ["flat", "broken"]
    assert all(
        f"{name}.json" in error for name, error in zip(failed.case, failed.error, strict=True)
    )
    assert len(list(out.glob("*.vtu"))) == len(list(out.glob("*.msh"))) == 18
    assert (table[table.status == "ok"].quads > 0).all()
    assert set(table.worker) <= set(client.scheduler_info()["workers"])
    on_disk = pd.read_csv(out / RESULTS_CSV)
    assert list(on_disk.case) == list(table.case)
    assert pd.read_parquet(out / RESULTS_PARQUET).equals(table)


def test_a_rerun_redoes_only_the_unfinished_and_the_changed_cases(client, tmp_path):
    files = [_rectangle(tmp_path / f"r{k}.json", 1 + k) for k in range(4)]
    out = tmp_path / "out"
    first = batch(files, outdir=out, method="ma", size=SIZE, client=client)
    assert (first.status == "ok").all() and not first.resumed.any()
    done = (out / "r0.vtu").stat().st_mtime_ns
    report_path(out, "r1").unlink()  # r1 was running when the batch was killed
    _rectangle(files[2], 7)  # r2's input changed since
    again = batch(files, outdir=out, method="ma", size=SIZE, client=client)
    assert list(again.resumed) == [True, False, False, True]
    assert (again.status == "ok").all()
    assert (out / "r0.vtu").stat().st_mtime_ns == done
    assert again.quads[2] > first.quads[2]


def test_a_case_is_done_only_with_its_options_and_every_output(tmp_path):
    case = Case("sq", _rectangle(tmp_path / "sq.json", 1), method="ma", size=SIZE)
    out = tmp_path / "out"
    assert run_case(case, outdir=out, formats=("vtu",)).status == "ok"
    assert finished_row(case, outdir=out, formats=("vtu",)).resumed
    assert finished_row(Case("sq", case.file, "ma", SIZE / 2), outdir=out, formats=("vtu",)) is None
    assert finished_row(case, outdir=out, formats=("vtu", "msh")) is None


def test_a_failing_case_is_a_row_and_writes_no_mesh(tmp_path):
    row = run_case(Case("flat", _bad(tmp_path / "flat.json")), outdir=tmp_path, formats=("vtu",))
    assert row.status == "failed" and "flat.json" in row.error and "\n" not in row.error
    assert not (tmp_path / "flat.vtu").exists()
    assert json.loads(report_path(tmp_path, "flat").read_text())["batch"]["status"] == "failed"


def test_tables_give_each_case_its_own_options(tmp_path):
    (tmp_path / "parts").mkdir()
    _rectangle(tmp_path / "parts" / "a.json", 1)
    (tmp_path / "cases.csv").write_text(
        "file,method,size\nparts/a.json,offset,0.1\nparts/a.json,,\n", encoding="utf-8"
    )
    (tmp_path / "cases.json").write_text(json.dumps({"cases": [{"file": "parts/a.json"}]}))
    cases = collect_cases([tmp_path / "cases.csv", tmp_path / "cases.json"], method="ma", size=0.5)
    assert [(c.name, c.method, c.size) for c in cases] == [
        ("a", "offset", 0.1),
        ("a-2", "ma", 0.5),
        ("a-3", "ma", 0.5),
    ]
    assert all(c.file == tmp_path / "parts" / "a.json" for c in cases)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("file,layers\na.json,3\n", "unknown column 'layers'"),
        ("name,size\na,1\n", "no 'file' column"),
        ("file,size\na.json,1\na.json,-1\n", "cases.csv:3: size must be a positive number"),
        ("file,method\na.json,x\n", "cases.csv:2: method must be one of auto, ma, offset"),
        ("name,file\n../up,a.json\n", "cases.csv:2: name '../up' must be a plain file name"),
    ],
)
def test_a_bad_table_is_refused_naming_the_place(tmp_path, table, message):
    (tmp_path / "cases.csv").write_text(table)
    with pytest.raises(InputError, match=message):
        collect_cases([tmp_path / "cases.csv"])


def _cli(argv, capsys) -> tuple[int, str]:
    try:
        status = main(argv)
    except SystemExit as stop:  # argparse's own checks exit from parse_args
        status = stop.code
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    ("inputs", "start"),
    [
        ([], "error: the following arguments are required: INPUT"),
        (["{d}/nothing-*.json"], "error: {d}/nothing-*.json: no file matches this pattern"),
        (["{d}/missing.json"], "error: {d}/missing.json: no such file"),
        (["{d}/cases.csv"], "error: {d}/cases.csv: unknown column 'layers'"),
        (["{d}/a.json", "--format", "vtu,xyzw"], "error: --format 'xyzw': no mesh writer"),
    ],
)
def test_bad_input_is_exit_2_before_any_work(tmp_path, capsys, inputs, start):
    _rectangle(tmp_path / "a.json", 1)
    (tmp_path / "cases.csv").write_text("file,layers\na.json,3\n")
    out = tmp_path / "out"
    status, err = _cli(["batch", *(a.format(d=tmp_path) for a in inputs), "-o", str(out)], capsys)
    assert status == 2
    assert err.startswith(start.format(d=tmp_path)) and err.count("\n") == 1
    assert not out.exists()


def test_a_missing_batch_extra_is_exit_2_before_any_work(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # import distributed fails
    out = tmp_path / "out"
    status, err = _cli(["batch", str(_rectangle(tmp_path / "a.json", 1)), "-o", str(out)], capsys)
    assert status == 2
    assert "pip install 'quadblock[batch]'" in err and err.count("\n") == 1
    assert not out.exists()


def test_a_scheduler_that_cannot_be_reached_is_exit_2(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(quadblock.batching, "CONNECT_SECONDS", 1)
    out = tmp_path / "out"
    argv = ["batch", str(_rectangle(tmp_path / "a.json", 1)), "-o", str(out)]
    status, err = _cli([*argv, "--scheduler", "tcp://127.0.0.1:9"], capsys)
    assert status == 2
    assert err.startswith("error: --scheduler tcp://127.0.0.1:9: cannot connect")
    assert err.count("\n") == 1 and not out.exists()


def test_scheduler_option_runs_on_the_cluster_at_that_address(tmp_path, capsys):
    from distributed import LocalCluster

    files = [str(_rectangle(tmp_path / f"r{k}.json", 1 + k)) for k in range(3)]
    out = tmp_path / "out"
    with LocalCluster(
        n_workers=2, threads_per_worker=1, processes=False, dashboard_address=":0"
    ) as cluster:
        argv = ["batch", *files, "--method", "ma", "--size", str(SIZE), "-o", str(out)]
        status = main([*argv, "--scheduler", cluster.scheduler_address])
        workers = set(cluster.scheduler_info["workers"])
    assert status == 0
    table = pd.read_csv(out / RESULTS_CSV)
    assert list(table.status) == ["ok"] * 3
    assert set(table.worker) <= workers
    assert "3 cases: 3 ok" in capsys.readouterr().out


def test_a_cluster_without_workers_fails_its_cases_instead_of_waiting(tmp_path, monkeypatch):
    from distributed import Client, LocalCluster

    monkeypatch.setattr(quadblock.batching, "NO_WORKER_SECONDS", 1)
    case = Case("a", _rectangle(tmp_path / "a.json", 1), "ma", SIZE)
    with (
        LocalCluster(n_workers=0, processes=False, dashboard_address=":0") as cluster,
        Client(cluster) as client,
    ):
        table = batch([case], outdir=tmp_path / "out", client=client)
    assert list(table.status) == ["failed"]
    assert table.error[0] == "no worker in the cluster for 1 s"


def _distributed_log_level() -> int:
    return logging.getLogger("distributed").getEffectiveLevel()


def test_dask_logs_nothing_below_critical_in_the_workers_and_the_scheduler(client):
    # A heartbeat that races the scheduler's close logs an ERROR with a traceback: that is
    # not the user's, so not even ERROR reaches stderr.
    levels = client.run(_distributed_log_level)
    assert set(levels.values()) == {logging.CRITICAL}
    assert client.run_on_scheduler(_distributed_log_level) == logging.CRITICAL  # here


def test_a_worker_killed_mid_case_is_replaced_and_the_case_retried_once(client, tmp_path):
    plate = tmp_path / "plate.json"
    plate.write_text(json.dumps(PLATE_WITH_HOLE.data))
    pids = client.run(os.getpid)
    killed = []

    def kill_the_worker_running_it():
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not killed:
            for _, event in client.get_events(STARTED_TOPIC):
                if event["case"] == "plate" and event["worker"] in pids:
                    os.kill(pids[event["worker"]], signal.SIGKILL)
                    killed.append(event["worker"])
                    break
            time.sleep(0.05)

    killer = threading.Thread(target=kill_the_worker_running_it)
    killer.start()
    table = batch([Case("plate", plate, "ma", 0.05)], outdir=tmp_path / "out", client=client)
    killer.join()
    assert killed, "the case never started"
    assert table.status[0] == "ok" and table.attempts[0] == 2
    assert table.worker[0] != killed[0]
    client.wait_for_workers(2, timeout=60)  # the nanny started a new one
    # ... with the set-up of the others (quiet logs), as a registered plugin gives it
    assert set(client.run(_distributed_log_level).values()) == {logging.CRITICAL}


def test_a_case_past_the_timeout_is_cancelled_and_reported(client, tmp_path):
    hang = tmp_path / "plate.json"  # at its size a run takes minutes
    hang.write_text(json.dumps(PLATE_WITH_HOLE.data))
    quick = _rectangle(tmp_path / "quick.json", 1)
    # 0.0014: about 4 million quads (under max_elements); at 0.002 (2 million) the faster
    # curve sampling let the case finish writing between its cancel and its worker's restart.
    cases = [Case("hang", hang, "ma", 0.0014), Case("quick", quick, "ma", SIZE)]
    t0 = time.monotonic()
    # 15 s: far below the hung case's minutes (4 million quads), far above the quick one's
    # second even on a loaded machine (at 5 s, a load of 20 timed the quick case out too).
    table = batch(cases, outdir=tmp_path / "out", timeout=15, client=client)
    assert time.monotonic() - t0 < 150
    assert list(table.status) == ["timeout", "ok"]
    assert "timeout of 15 s" in table.error[0]
    assert not (tmp_path / "out" / "hang.vtu").exists()
    # Its worker was restarted: the process running the hung case is gone.
    assert table.worker[0] not in client.scheduler_info()["workers"]


def test_a_case_s_warnings_are_in_its_row_not_on_stderr(tmp_path, capfd):
    plate = Path(__file__).resolve().parents[1] / "examples" / "plate_with_hole.svg"
    row = run_case(Case("plate", plate, "ma", SIZE), outdir=tmp_path, formats=("vtu",))
    assert row.status == "ok"
    assert "stroke" in row.warnings
    assert "stroke" not in capfd.readouterr().err


def _progress(done, failed, resumed=0):
    row = CaseRow.of(Case("a", Path("a.json")), "ok", input_hash="-")
    return BatchProgress(total=10, done=done, failed=failed, resumed=resumed, row=row)


def test_batch_bar_shows_done_failed_rate_and_eta_on_a_terminal():
    stream = io.StringIO()
    with BatchBar(10, stream=stream, terminal=True) as bar:
        bar(_progress(4, 1, resumed=2))
        assert bar.fields(_progress(4, 1, resumed=2))["failed"] == 1
        figures = bar.fields(_progress(4, 1, resumed=2))
    assert figures["rate"].endswith("cases/s") and figures["eta"].startswith("eta ")
    assert "4/10" in stream.getvalue()


def test_batch_bar_is_silent_off_a_terminal():
    stream = io.StringIO()
    with BatchBar(10, stream=stream, terminal=False) as bar:
        bar(_progress(1, 0))
    assert stream.getvalue() == ""


def test_relative_paths_mean_the_drivers_folder_whatever_the_workers(client, tmp_path, monkeypatch):
    driver = tmp_path / "driver"
    driver.mkdir()
    _rectangle(driver / "r.json", 1)
    # The workers started in another folder (the fixture's), as on a cluster started elsewhere.
    monkeypatch.chdir(driver)
    table = batch(["r.json"], outdir="out", method="ma", size=SIZE, client=client)
    assert list(table.status) == ["ok"], list(table.error)
    assert (driver / "out" / "r.vtu").is_file()


def test_a_vtm_folder_that_is_also_a_case_folder_is_refused_before_any_work(tmp_path, capsys):
    source = _rectangle(tmp_path / "sq.json", 1)
    out = tmp_path / "out"
    assert main(["batch", str(source), "-o", str(out), "--format", "vtm,foam"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "replaces whole" in err
    assert not (out / "results.csv").exists()


def test_what_a_timed_out_case_wrote_in_the_race_with_its_cancel_is_removed(tmp_path):
    # The race of the timeout test, made deterministic: the case's worker finished writing
    # after the driver had given the case its timeout row.
    from quadblock.batching import _retract_timed_out

    since = time.time()
    out = tmp_path / "out"
    (out / "hang").mkdir(parents=True)
    (out / "hang" / "hang.foam").write_text("")
    (out / "hang.vtu").write_text("late")
    (out / "hang.report.json").write_text(json.dumps({"batch": {"status": "ok"}}))
    (out / "old.vtu").write_text("an earlier run's")
    os.utime(out / "old.vtu", (since - 3600, since - 3600))
    (out / "quick.vtu").write_text("ok")
    hang = CaseRow.of(Case("hang", tmp_path / "h.json"), "timeout", error="past", input_hash="-")
    old = CaseRow.of(Case("old", tmp_path / "o.json"), "timeout", error="past", input_hash="-")
    quick = CaseRow.of(Case("quick", tmp_path / "q.json"), "ok", input_hash="-")
    _retract_timed_out([hang, old, quick], outdir=out, formats=("vtu", "foam"), since=since)
    assert not (out / "hang.vtu").exists() and not (out / "hang").exists()
    report = json.loads((out / "hang.report.json").read_text())["batch"]
    assert report["status"] == "timeout"  # a rerun runs it again, not resumes it as done
    assert (out / "old.vtu").read_text() == "an earlier run's"
    assert (out / "quick.vtu").exists()
