"""Run a study's cases on Dask (or serially), resumably.

:func:`run_study` skips the cases that already have a record in ``OUT/cases``,
submits the others to a ``dask.distributed`` cluster and writes each record on the
client side as its result arrives, so a record is written once, and only for a
case that completed. At the end it writes ``OUT/results.parquet``.

From the command line::

    python -m featherbond.studies.runner STUDY.toml --out DIR [--scheduler ADDR|serial]
        [--workers N] [--retry-failed] [--no-progress]

Running the same command again after an interruption resumes the study.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import math
import os
import socket
import sys
import time
import traceback
import uuid
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from featherbond.studies import store
from featherbond.studies.spec import Case, Study, StudyError, _find_line, load_study

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = [
    "DEFAULT_WORKER_ENV",
    "CaseImportError",
    "SweepSummary",
    "execute_case",
    "import_case",
    "local_client",
    "main",
    "run_study",
]

#: Environment set in every worker of a cluster started by :func:`run_study`:
#: one case per core, so numerical libraries must not start thread pools.
DEFAULT_WORKER_ENV: dict[str, str] = {
    "OMP_NUM_THREADS": "1",
    "OPENBLAS_NUM_THREADS": "1",
    "MKL_NUM_THREADS": "1",
}

_log = logging.getLogger(__name__)


class CaseImportError(ImportError):
    """The case function named by a study cannot be imported where the case runs.

    This is not a failure of one case but of the whole study, so :func:`run_study`
    records nothing and stops with a :class:`~featherbond.studies.spec.StudyError`.
    """


@dataclass(frozen=True)
class SweepSummary:
    """What a call of :func:`run_study` did.

    Attributes
    ----------
    study : str
        Name of the study.
    out : Path
        Output directory.
    n_total : int
        Number of cases in the study.
    n_skipped : int
        Cases that already had a record when the run started (resume).
    n_ok, n_failed : int
        Cases run by this call that succeeded / failed (raised, lacked a metric,
        or killed their worker).
    n_lost : int
        Cases submitted but not recorded because the cluster went away (their
        futures were cancelled); a later run picks them up.
    wall_s : float
        Wall time of the whole call, seconds (cluster start-up and the final
        table included).
    run_s : float
        Wall time from the first submission to the last record written, seconds.
    n_workers : int
        Workers used (1 for the serial path, 0 if nothing had to run).
    scheduler : str
        ``"serial"``, ``"local"`` (a cluster started by the call), the address
        of an existing scheduler, or ``""`` if nothing had to run.
    results : Path
        The ``results.parquet`` written at the end.
    """

    study: str
    out: Path
    n_total: int
    n_skipped: int
    n_ok: int
    n_failed: int
    n_lost: int = 0
    wall_s: float = 0.0
    run_s: float = 0.0
    n_workers: int = 0
    scheduler: str = ""
    results: Path = field(default_factory=Path)

    @property
    def n_run(self) -> int:
        """Cases recorded by this call (``n_ok + n_failed``)."""
        return self.n_ok + self.n_failed

    @property
    def complete(self) -> bool:
        """True if every case of the study now has a record."""
        return self.n_skipped + self.n_run == self.n_total

    def __str__(self) -> str:
        return (
            f"{self.study}: {self.n_total} cases, {self.n_skipped} skipped, "
            f"{self.n_ok} ok, {self.n_failed} failed"
            + (f", {self.n_lost} lost" if self.n_lost else "")
            + f" in {self.wall_s:.1f} s ({self.scheduler or 'nothing to run'}"
            + (f", {self.n_workers} workers)" if self.n_workers else ")")
        )


# ----------------------------------------------------------------------------- worker side

_CASE_CACHE: dict[str, Callable[[dict[str, Any]], Mapping[str, Any]]] = {}


def import_case(ref: str) -> Callable[[dict[str, Any]], Mapping[str, Any]]:
    """Import the case function named ``"package.module:function"``.

    Parameters
    ----------
    ref : str
        Module and attribute, separated by a colon.

    Returns
    -------
    callable
        The case function (cached per process).

    Raises
    ------
    CaseImportError
        If the module cannot be imported or has no such callable.
    """
    func = _CASE_CACHE.get(ref)
    if func is not None:
        return func
    module_name, sep, attr = ref.partition(":")
    if not sep or not module_name or not attr:
        raise CaseImportError(f"case {ref!r} is not of the form 'package.module:function'")
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:
        raise CaseImportError(
            f"cannot import module {module_name!r} of case {ref!r}: {type(exc).__name__}: {exc}"
        ) from exc
    found = getattr(module, attr, None)
    if not callable(found):
        raise CaseImportError(f"module {module_name!r} has no function {attr!r}")
    _CASE_CACHE[ref] = found
    return found


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return str(get_worker().address)
    except (ImportError, ValueError):
        return f"serial@{socket.gethostname()}:{os.getpid()}"


def _error_message(exc: BaseException) -> str:
    text = str(exc)
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def _extract_metrics(
    result: Any, metrics: Sequence[str]
) -> tuple[dict[str, float | None], str]:
    """Pick the study's metrics out of a case result; return them and a problem (or "")."""
    if not isinstance(result, Mapping):
        return dict.fromkeys(metrics), (
            f"case returned {type(result).__name__}, expected a dict of metric name -> float"
        )
    values: dict[str, float | None] = {}
    problems: list[str] = []
    for name in metrics:
        if name not in result:
            values[name] = None
            problems.append(f"missing metric '{name}'")
            continue
        raw = result[name]
        try:
            if isinstance(raw, str | bytes):
                raise TypeError
            values[name] = float(raw)
        except (TypeError, ValueError):
            values[name] = None
            problems.append(f"metric '{name}' is not a number: {raw!r}")
    if problems:
        returned = ", ".join(map(str, result)) or "nothing"
        return values, "; ".join(problems) + f" (case returned: {returned})"
    return values, ""


def execute_case(
    ref: str, metrics: Sequence[str], case_id: str, params: Mapping[str, Any]
) -> dict[str, Any]:
    """Run one case and return its record; this is the task sent to the workers.

    Parameters
    ----------
    ref : str
        The case function, ``"package.module:function"``, imported here.
    metrics : sequence of str
        The metrics to keep.
    case_id : str
        The case's id.
    params : mapping
        Its parameters (a copy is passed to the case function).

    Returns
    -------
    dict
        A record (see :func:`featherbond.studies.store.make_record`): status
        ``"ok"``, or ``"failed"`` with the message of the exception the case
        function raised or of the metric that is missing.

    Raises
    ------
    CaseImportError
        If the case function cannot be imported (a study error, not a case's).
    """
    func = import_case(ref)
    worker = _worker_name()
    start = time.perf_counter()
    try:
        result = func(dict(params))
    except (Exception, SystemExit) as exc:
        wall = time.perf_counter() - start
        return store.make_record(
            case_id,
            params,
            dict.fromkeys(metrics),
            store.STATUS_FAILED,
            _error_message(exc),
            wall,
            worker,
            traceback=traceback.format_exc(),
        )
    wall = time.perf_counter() - start
    values, problem = _extract_metrics(result, metrics)
    status = store.STATUS_FAILED if problem else store.STATUS_OK
    return store.make_record(case_id, params, values, status, problem, wall, worker)


# ----------------------------------------------------------------------------- client side


@contextmanager
def local_client(
    n_workers: int | None = None, worker_env: Mapping[str, str] | None = None
) -> Iterator[Client]:
    """Start a local cluster configured for studies and yield a Client for it.

    This is the cluster :func:`run_study` starts when no scheduler is given; use it
    directly to run several studies on one cluster (pass the client as
    ``scheduler``).

    Parameters
    ----------
    n_workers : int, optional
        Worker processes, one thread each; default ``os.cpu_count() or 2``.
    worker_env : mapping, optional
        Environment of the workers, added to :data:`DEFAULT_WORKER_ENV`.

    Yields
    ------
    distributed.Client
        Connected to a ``LocalCluster`` on 127.0.0.1 without dashboard, with
        quiet logging, ``allowed-failures = 0`` (a task whose worker dies fails
        instead of being rerun elsewhere) and ``worker-saturation = 1.0`` (a
        worker holds only the case it runs, so a crash fails only that case).
        Cluster and client are closed on exit.
    """
    import dask
    from distributed import Client, LocalCluster

    n = n_workers if n_workers is not None else (os.cpu_count() or 2)
    if n < 1:
        raise ValueError(f"n_workers must be at least 1, got {n}")
    env = {**DEFAULT_WORKER_ENV, **(worker_env or {})}
    config = {
        "distributed.scheduler.allowed-failures": 0,
        "distributed.scheduler.worker-saturation": 1.0,
    }
    with dask.config.set(config):
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            # no dashboard; the scheduler's small HTTP server (health, metrics) gets a
            # free loopback port instead of 8787, so several clusters can coexist
            dashboard_address="127.0.0.1:0",
            scheduler_kwargs={"dashboard": False},
            silence_logs=logging.CRITICAL,
            env=env,
        )
    try:
        client = Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()


@contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence distributed's client-side logging (connection noise at shutdown)."""
    logger = logging.getLogger("distributed")
    old = logger.level
    logger.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        logger.setLevel(old)


def _progress_bar(total: int, name: str, progress: bool) -> Any:
    from tqdm.auto import tqdm

    return tqdm(
        total=total,
        desc=name,
        unit="case",
        disable=None if progress else True,  # None: off when not a tty
        file=sys.stderr,
        dynamic_ncols=True,
    )


class _Recorder:
    """Client-side bookkeeping: write records, count outcomes, drive the bar."""

    def __init__(self, out: Path, bar: Any) -> None:
        self.out = out
        self.bar = bar
        self.n_ok = 0
        self.n_failed = 0
        self.n_lost = 0
        self.last = time.perf_counter()

    def record(self, record: Mapping[str, Any]) -> None:
        store.write_record(self.out, record)
        if record["status"] == store.STATUS_OK:
            self.n_ok += 1
        else:
            self.n_failed += 1
        self.last = time.perf_counter()
        self.bar.update(1)
        self.bar.set_postfix(ok=self.n_ok, failed=self.n_failed, refresh=False)


def _import_study_error(study: Study, exc: BaseException) -> StudyError:
    line = None
    try:
        line = _find_line(Path(study.source).read_text(encoding="utf-8"), "study", "case")
    except (OSError, ValueError):
        pass
    return StudyError(str(exc), study.source, "study.case", line)


def _run_serial(study: Study, todo: list[Case], rec: _Recorder) -> None:
    try:
        import_case(study.case)
    except CaseImportError as exc:
        raise _import_study_error(study, exc) from exc
    for case in todo:
        rec.record(execute_case(study.case, study.metrics, case.id, case.params))


def _run_dask(study: Study, todo: list[Case], rec: _Recorder, client: Client) -> None:
    from distributed import as_completed
    from distributed.scheduler import KilledWorker

    token = uuid.uuid4().hex[:8]
    n = len(todo)
    # one client.map call: one graph update on the scheduler instead of one per case
    submitted = client.map(
        execute_case,
        [study.case] * n,
        [list(study.metrics)] * n,
        [case.id for case in todo],
        [case.params for case in todo],
        key=[f"{study.name}-case-{case.id}-{token}" for case in todo],
        pure=False,
        retries=0,
    )
    futures = dict(zip(submitted, todo, strict=True))
    del submitted
    try:
        for fut in as_completed(list(futures), loop=client.loop):
            case = futures.pop(fut)
            if fut.status == "cancelled":
                rec.n_lost += 1
                continue
            try:
                record = fut.result()
            except CaseImportError as exc:
                raise _import_study_error(study, exc) from exc
            except KilledWorker as exc:
                record = store.make_record(
                    case.id,
                    case.params,
                    dict.fromkeys(study.metrics),
                    store.STATUS_FAILED,
                    f"the worker died while running this case ({_error_message(exc)})",
                    math.nan,
                    "",
                )
            except Exception as exc:  # any other error of the task itself
                if fut.status == "cancelled":
                    rec.n_lost += 1
                    continue
                record = store.make_record(
                    case.id,
                    case.params,
                    dict.fromkeys(study.metrics),
                    store.STATUS_FAILED,
                    _error_message(exc),
                    math.nan,
                    "",
                )
            rec.record(record)
            fut.release()
    finally:
        if futures:
            client.cancel(list(futures))


def _study_info(study: Study) -> dict[str, Any]:
    return {
        "name": study.name,
        "case": study.case,
        "metrics": list(study.metrics),
        "fixed": study.fixed,
        "vary": study.vary,
        "description": study.description,
        "source": study.source,
        "n_cases": study.n_cases,
    }


def run_study(
    study: Study | str | Path,
    out: str | Path,
    scheduler: str | Client | None = None,
    n_workers: int | None = None,
    progress: bool = True,
    retry_failed: bool = False,
    worker_env: Mapping[str, str] | None = None,
) -> SweepSummary:
    """Run the cases of a study that have no record yet, and write the results table.

    Parameters
    ----------
    study : Study or path
        The study, or the path of a study file.
    out : str or Path
        Output directory (created if needed). Cases with a record in
        ``OUT/cases`` are skipped; each new record is written there atomically
        as soon as its case completes.
    scheduler : str or distributed.Client, optional
        ``None`` (default): start a ``LocalCluster`` of ``n_workers``
        single-threaded worker processes on 127.0.0.1 (no dashboard, quiet
        logging) for this call. ``"serial"``: run the cases one after another in
        this process, without Dask. Any other string: the address of an existing
        scheduler (``"tcp://host:8786"``) to connect a Client to. A
        ``distributed.Client`` is used as it is and left open.
    n_workers : int, optional
        Workers of the local cluster; default ``os.cpu_count() or 2``, never more
        than the number of cases to run. Ignored for an existing cluster.
    progress : bool
        Show a tqdm progress bar (only when stderr is a terminal).
    retry_failed : bool
        Also rerun the cases whose record says ``"failed"`` (their record is
        replaced).
    worker_env : mapping, optional
        Environment variables for the workers of the local cluster, added to
        :data:`DEFAULT_WORKER_ENV`.

    Returns
    -------
    SweepSummary

    Raises
    ------
    StudyError
        If the case function cannot be imported; nothing is recorded then.
    StoreLockedError
        If another run is writing into ``out``.

    Notes
    -----
    Tasks are submitted with ``retries=0`` and, on a cluster started here (see
    :func:`local_client`), the scheduler's ``allowed-failures`` is 0 and its
    ``worker-saturation`` 1.0: a case is never rerun silently, and a case whose
    worker dies is recorded as failed without blaming another. Interrupting the
    call (Ctrl-C, kill) loses only the cases that were running; the next call runs
    them.
    """
    t0 = time.perf_counter()
    if n_workers is not None and n_workers < 1:
        raise ValueError(f"n_workers must be at least 1, got {n_workers}")
    if not isinstance(study, Study):
        study = load_study(study)
    out = Path(out)
    with store.lock_out(out):
        store.cases_dir(out).mkdir(parents=True, exist_ok=True)
        store.remove_stale_temp_files(out)
        store.write_json_atomic(out / "study.json", _study_info(study))

        cases = study.cases()
        done = store.completed_ids(out)
        if retry_failed:
            done -= store.failed_ids(out)
        todo = [c for c in cases if c.id not in done]
        n_skipped = len(cases) - len(todo)

        bar = _progress_bar(len(cases), study.name, progress)
        bar.update(n_skipped)
        rec = _Recorder(out, bar)
        label, workers = "", 0
        t_run = time.perf_counter()
        try:
            if todo and scheduler == "serial":
                label, workers = "serial", 1
                t_run = time.perf_counter()
                _run_serial(study, todo, rec)
            elif todo:
                with _quiet_distributed(), _client_for(scheduler, n_workers, len(todo),
                                                       worker_env) as (client, label):
                    workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
                    t_run = time.perf_counter()
                    _run_dask(study, todo, rec, client)
        finally:
            bar.close()
        run_s = rec.last - t_run if rec.n_ok + rec.n_failed else 0.0
        store.collect(out, study, write=True)
    return SweepSummary(
        study=study.name,
        out=out,
        n_total=len(cases),
        n_skipped=n_skipped,
        n_ok=rec.n_ok,
        n_failed=rec.n_failed,
        n_lost=rec.n_lost,
        wall_s=time.perf_counter() - t0,
        run_s=run_s,
        n_workers=workers,
        scheduler=label,
        results=out / store.RESULTS_FILE,
    )


@contextmanager
def _client_for(
    scheduler: str | Client | None,
    n_workers: int | None,
    n_todo: int,
    worker_env: Mapping[str, str] | None,
) -> Iterator[tuple[Client, str]]:
    from distributed import Client

    if isinstance(scheduler, Client):
        yield scheduler, str(scheduler.scheduler.address if scheduler.scheduler else "client")
        return
    if scheduler is None:
        n = n_workers if n_workers is not None else (os.cpu_count() or 2)
        with local_client(min(n, n_todo), worker_env) as client:
            yield client, "local"
        return
    client = Client(scheduler, set_as_default=False, timeout="30s")
    try:
        yield client, str(scheduler)
    finally:
        client.close()


# ----------------------------------------------------------------------------- command line


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m featherbond.studies.runner",
        description="Run (or resume) a parameter study on Dask.",
    )
    p.add_argument("study", type=Path, help="study file (TOML)")
    p.add_argument("--out", "-o", type=Path, default=None,
                   help="output directory (default: results/studies/<study name>)")
    p.add_argument("--scheduler", default=None,
                   help="'serial', or the address of an existing Dask scheduler "
                        "(default: start a local cluster)")
    p.add_argument("--workers", "-j", type=int, default=None,
                   help="workers of the local cluster (default: number of CPUs)")
    p.add_argument("--retry-failed", action="store_true", help="rerun the failed cases too")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Command-line entry point.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when the study ran to the end (failed cases are results, not errors;
        the summary line reports them), 2 for an error in the study file or its
        case function, 3 if another run holds the output directory, 130 on Ctrl-C.
    """
    args = _parser().parse_args(argv)
    try:
        study = load_study(args.study)
        out = args.out if args.out is not None else Path("results/studies") / study.name
        summary = run_study(
            study,
            out,
            scheduler=args.scheduler,
            n_workers=args.workers,
            progress=not args.no_progress,
            retry_failed=args.retry_failed,
        )
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except store.StoreLockedError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("interrupted: rerun the same command to resume", file=sys.stderr)
        return 130
    print(summary)
    print(f"results: {summary.results}")
    return 0


if __name__ == "__main__":
    # Call main() through the package module, not this __main__ copy, so that the
    # functions sent to the workers are pickled by reference to
    # featherbond.studies.runner (importable there) rather than by value.
    from featherbond.studies import runner as _runner

    sys.exit(_runner.main())
