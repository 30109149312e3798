"""Parameter studies: sweep a case function over a parameter space, on Dask.

A study file (TOML, see :mod:`featherbond.studies.spec` and ``docs/studies.md``)
names a case function ``"package.module:function"``, the metrics to keep, fixed
parameters and the parameters to vary. :func:`run_study` runs every case that has
no record yet in the output directory, on a local or existing Dask cluster or
serially, writing one JSON record per case as it completes, then the table
``results.parquet`` (:func:`collect`).

Examples
--------
>>> from featherbond.studies import load_study, run_study       # doctest: +SKIP
>>> summary = run_study(load_study("feathers.toml"), "out/feathers", n_workers=2)
>>> summary.n_ok, summary.n_failed
"""

from typing import TYPE_CHECKING, Any

from featherbond.studies.spec import Case, Study, StudyError, case_id, load_study, parse_study
from featherbond.studies.store import (
    StoreLockedError,
    collect,
    completed_ids,
    failed_ids,
    iter_records,
    read_record,
    write_record,
)

if TYPE_CHECKING:  # pragma: no cover
    from featherbond.studies.runner import (
        CaseImportError,
        SweepSummary,
        execute_case,
        import_case,
        local_client,
        main,
        run_study,
    )

# The runner is imported on first use, so that ``python -m featherbond.studies.runner``
# does not find it already imported by the package (runpy warns about that).
_RUNNER_NAMES = frozenset(
    {
        "CaseImportError",
        "SweepSummary",
        "execute_case",
        "import_case",
        "local_client",
        "main",
        "run_study",
    }
)


def __getattr__(name: str) -> Any:
    if name in _RUNNER_NAMES:
        from featherbond.studies import runner

        return getattr(runner, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "Case",
    "CaseImportError",
    "StoreLockedError",
    "Study",
    "StudyError",
    "SweepSummary",
    "case_id",
    "collect",
    "completed_ids",
    "execute_case",
    "failed_ids",
    "import_case",
    "iter_records",
    "load_study",
    "local_client",
    "main",
    "parse_study",
    "read_record",
    "run_study",
    "write_record",
]
