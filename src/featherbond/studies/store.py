"""The result store of a study: one JSON file per finished case, and a table of them all.

Layout of an output directory ``OUT``::

    OUT/
      study.json          the study that was run (provenance)
      cases/<id>.json     one record per finished case, written atomically
      results.parquet     one row per case, written by :func:`collect`
      .lock               held by the run that is writing into OUT

A record is written to a temporary file in ``cases/``, flushed, fsync'ed and moved
into place with :func:`os.replace`, so ``cases/<id>.json`` either does not exist or
holds a complete record: its presence is what "this case is done" means.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from featherbond.studies.spec import Study

__all__ = [
    "CASES_DIR",
    "RESULTS_FILE",
    "STATUS_FAILED",
    "STATUS_OK",
    "StoreLockedError",
    "case_file",
    "cases_dir",
    "collect",
    "completed_ids",
    "failed_ids",
    "iter_records",
    "lock_out",
    "make_record",
    "read_record",
    "remove_stale_temp_files",
    "write_json_atomic",
    "write_record",
]

CASES_DIR = "cases"
RESULTS_FILE = "results.parquet"
STATUS_OK = "ok"
STATUS_FAILED = "failed"
_RECORD_FORMAT = 1
_TMP_SUFFIX = ".tmp"


class StoreLockedError(RuntimeError):
    """Another process is running a study into the same output directory."""


def cases_dir(out: str | Path) -> Path:
    """Return ``OUT/cases``."""
    return Path(out) / CASES_DIR


def case_file(out: str | Path, case_id: str) -> Path:
    """Return ``OUT/cases/<case_id>.json``."""
    return cases_dir(out) / f"{case_id}.json"


def write_json_atomic(path: str | Path, data: Any) -> Path:
    """Write ``data`` as JSON to ``path`` atomically.

    The JSON goes to a temporary file in the same directory, which is flushed,
    fsync'ed and then renamed over ``path`` with :func:`os.replace`. Readers see
    either the old file, no file, or the whole new one; a killed process leaves at
    most a temporary file. The directory itself is not fsync'ed (that would double
    the cost of a record): after a machine crash the newest renames may be
    missing, so those cases run again, but no record is ever truncated.

    Parameters
    ----------
    path : str or Path
        Destination file; its directory must exist.
    data : object
        JSON-able data. Non-finite floats are written as ``NaN``/``Infinity``
        (Python's JSON dialect).

    Returns
    -------
    Path
        ``path``.
    """
    target = Path(path)
    fd, tmp = tempfile.mkstemp(
        dir=target.parent, prefix=f".{target.stem}.", suffix=_TMP_SUFFIX
    )
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1, sort_keys=False)
            fh.write("\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return target


def make_record(
    case_id: str,
    params: Mapping[str, Any],
    metrics: Mapping[str, float | None],
    status: str,
    message: str = "",
    wall_s: float = math.nan,
    worker: str = "",
    **extra: Any,
) -> dict[str, Any]:
    """Build a case record (the content of ``cases/<id>.json``).

    Parameters
    ----------
    case_id : str
        The case's id.
    params : mapping
        The parameters it was run with.
    metrics : mapping
        Metric name -> value; ``None`` for a metric that has no value.
    status : {"ok", "failed"}
        Outcome.
    message : str
        Error message for a failed case, else ``""``.
    wall_s : float
        Wall time of the case function, seconds.
    worker : str
        Where it ran (Dask worker address or ``"serial@host:pid"``).
    **extra
        Further JSON-able fields (e.g. ``traceback``, ``study``).

    Returns
    -------
    dict
    """
    if status not in (STATUS_OK, STATUS_FAILED):
        raise ValueError(f"status must be 'ok' or 'failed', got {status!r}")
    record: dict[str, Any] = {
        "format": _RECORD_FORMAT,
        "id": case_id,
        "status": status,
        "message": message,
        "params": dict(params),
        "metrics": dict(metrics),
        "wall_s": wall_s,
        "worker": worker,
        "finished": _dt.datetime.now(_dt.UTC).isoformat(timespec="milliseconds"),
    }
    record.update(extra)
    return record


def write_record(out: str | Path, record: Mapping[str, Any]) -> Path:
    """Write a case record atomically to ``OUT/cases/<id>.json``.

    Parameters
    ----------
    out : str or Path
        Output directory of the study (``cases/`` is created if needed).
    record : mapping
        A record from :func:`make_record`.

    Returns
    -------
    Path
        The record file.
    """
    directory = cases_dir(out)
    directory.mkdir(parents=True, exist_ok=True)
    return write_json_atomic(directory / f"{record['id']}.json", dict(record))


def read_record(path: str | Path) -> dict[str, Any]:
    """Read one record file."""
    with open(path, encoding="utf-8") as fh:
        data: dict[str, Any] = json.load(fh)
    return data


def _record_files(out: str | Path) -> list[Path]:
    directory = cases_dir(out)
    if not directory.is_dir():
        return []
    return sorted(
        p for p in directory.iterdir() if p.suffix == ".json" and not p.name.startswith(".")
    )


def completed_ids(out: str | Path) -> set[str]:
    """Return the ids of the cases that have a record in ``OUT/cases``.

    Parameters
    ----------
    out : str or Path
        Output directory.

    Returns
    -------
    set of str
        Ids of finished cases, ``ok`` or ``failed``. Temporary files of writes
        that were interrupted are not counted.
    """
    return {p.stem for p in _record_files(out)}


def iter_records(out: str | Path) -> Iterator[dict[str, Any]]:
    """Yield every record in ``OUT/cases``, sorted by id."""
    for path in _record_files(out):
        yield read_record(path)


def failed_ids(out: str | Path) -> set[str]:
    """Return the ids of the cases whose record has status ``"failed"``."""
    return {r["id"] for r in iter_records(out) if r.get("status") != STATUS_OK}


def remove_stale_temp_files(out: str | Path) -> int:
    """Delete temporary files left in ``OUT/cases`` by a run that was killed mid-write.

    Only call this while holding :func:`lock_out`. Returns the number removed.
    """
    directory = cases_dir(out)
    if not directory.is_dir():
        return 0
    n = 0
    for p in directory.iterdir():
        if p.name.startswith(".") and p.name.endswith(_TMP_SUFFIX):
            with contextlib.suppress(OSError):
                p.unlink()
                n += 1
    return n


@contextlib.contextmanager
def lock_out(out: str | Path) -> Iterator[Path]:
    """Hold an exclusive lock on an output directory for the duration of a run.

    The lock is an ``flock`` on ``OUT/.lock``, released when the block ends or the
    process dies (even by SIGKILL). On platforms without ``fcntl`` it is a no-op.

    Raises
    ------
    StoreLockedError
        If another process holds the lock.
    """
    directory = Path(out)
    directory.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # pragma: no cover - Windows
        yield directory
        return
    fd = os.open(directory / ".lock", os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError as exc:
            raise StoreLockedError(
                f"{directory}: another run is writing into this directory"
            ) from exc
        yield directory
    finally:
        os.close(fd)  # closing releases the flock


def _metric_value(value: Any) -> float:
    if value is None:
        return math.nan
    try:
        return float(value)
    except (TypeError, ValueError):
        return math.nan


def collect(out: str | Path, study: Study | None = None, write: bool = True) -> pd.DataFrame:
    """Gather the case records into one table and write ``OUT/results.parquet``.

    Parameters
    ----------
    out : str or Path
        Output directory.
    study : Study, optional
        If given, only the records of this study's cases are kept, in the order of
        :meth:`Study.cases`, with its parameter and metric columns (in file
        order). Otherwise every record is kept, sorted by id, with the union of
        their parameter and metric names.
    write : bool
        Write the table to ``OUT/results.parquet`` (atomically, with pyarrow).

    Returns
    -------
    pandas.DataFrame
        One row per case: ``case_id``, one column per parameter, one float column
        per metric (NaN where the case failed or lacked it), ``status``,
        ``message``, ``wall_s`` and ``worker``.
    """
    records = {r["id"]: r for r in iter_records(out)}
    if study is not None:
        ordered = [records[c.id] for c in study.iter_cases() if c.id in records]
        param_names = study.param_names
        metric_names = list(study.metrics)
    else:
        ordered = [records[k] for k in sorted(records)]
        param_names, metric_names = [], []
        for r in ordered:
            param_names += [k for k in r.get("params", {}) if k not in param_names]
            metric_names += [k for k in r.get("metrics", {}) if k not in metric_names]

    columns: dict[str, list[Any]] = {"case_id": [r["id"] for r in ordered]}
    for name in param_names:
        columns[name] = [r.get("params", {}).get(name) for r in ordered]
    for name in metric_names:
        columns[name] = [_metric_value(r.get("metrics", {}).get(name)) for r in ordered]
    columns["status"] = [r.get("status", STATUS_FAILED) for r in ordered]
    columns["message"] = [r.get("message", "") for r in ordered]
    columns["wall_s"] = [_metric_value(r.get("wall_s")) for r in ordered]
    columns["worker"] = [r.get("worker", "") for r in ordered]

    frame = pd.DataFrame(columns)
    for name in metric_names + ["wall_s"]:
        frame[name] = frame[name].astype("float64")
    if write:
        target = Path(out) / RESULTS_FILE
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=".results.", suffix=_TMP_SUFFIX)
        os.close(fd)
        try:
            frame.to_parquet(tmp, engine="pyarrow", index=False)
            os.replace(tmp, target)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    return frame
