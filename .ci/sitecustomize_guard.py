"""Installed as ``sitecustomize.py`` into the smoke test's venv by ``.ci/installed.sh``.

Every Python process of that venv (the ``featherbond`` command, ``python -m``, Dask
workers) records each file or folder it opens under ``FEATHERBOND_FORBIDDEN_ROOT`` (the
source tree) in ``FEATHERBOND_FORBIDDEN_LOG``; the smoke test fails if that log is not
empty. An installed package must read its data from the package, never from a checkout.
"""

import os
import sys
import threading

_ROOT = os.environ.get("FEATHERBOND_FORBIDDEN_ROOT")
_LOG = os.environ.get("FEATHERBOND_FORBIDDEN_LOG")
_EVENTS = {"open", "os.listdir", "os.scandir", "os.chdir", "glob.glob", "os.walk"}
_busy = threading.local()


def _guard(event, args):
    if event not in _EVENTS or not args or getattr(_busy, "on", False):
        return
    path = args[0]
    if isinstance(path, int) or path is None:
        return
    _busy.on = True
    try:
        full = os.path.realpath(os.fsdecode(path))
        if full == _ROOT or full.startswith(_ROOT + os.sep):
            with open(_LOG, "a", encoding="utf-8") as fh:
                fh.write(f"{os.getpid()} {event} {full} argv={sys.argv!r}\n")
    except Exception:  # the guard never breaks the program it watches
        pass
    finally:
        _busy.on = False


if _ROOT and _LOG:
    _ROOT = os.path.realpath(_ROOT)
    sys.addaudithook(_guard)
