"""Create (or reuse) the BondGraphTools 0.4.6 peer environment at benchmarks/.peers/bgt.

Usage::

    python benchmarks/peers/setup_bgt.py [--venv PATH] [--force] [--no-sim] [--no-apt]

BondGraphTools 0.4.6 (2022) is pure Python but needs a 2022-era stack: it uses ``np.NaN``
(removed in numpy 2) and was written against sympy 1.10-1.12, so its venv pins numpy 1.26,
scipy 1.13, matplotlib 3.8 and sympy 1.12, all of which ship wheels for Python 3.11.

Its ``simulate`` needs ``scikits.odes`` (SUNDIALS IDA), which compiles against a system
SUNDIALS.  SUNDIALS 6 (Debian 12's ``libsundials-dev``) needs scikits-odes(-sundials)
3.0.0; 3.1 needs SUNDIALS 7.  When the headers are missing and this runs as root on a
machine with apt-get, it installs ``libsundials-dev`` (a large package: it pulls MPI and
PETSc) unless ``--no-apt``.  If the solver still cannot be had, the venv is kept without
it and the benchmark reports the simulate column as skipped with the reason.

The result is written to ``<venv>/featherbond-peer.json``; a later run with the same
requirements reuses a working venv and only prints that status (idempotent); ``--force``
rebuilds it (e.g. to retry the solver after installing SUNDIALS).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import venv
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_VENV = HERE.parent / ".peers" / "bgt"
STATUS_NAME = "featherbond-peer.json"

CORE = [
    "BondGraphTools==0.4.6",
    "sympy==1.12",
    "mpmath==1.3.0",
    "numpy==1.26.4",
    "scipy==1.13.1",
    "matplotlib==3.8.4",
    "networkx>=3,<3.7",
    "PyYAML>=6",
    "ordered-set==4.1.0",
]
# SUNDIALS major version -> scikits.odes pins (scikits.odes itself is installed --no-deps:
# BondGraphTools only needs its IDA wrapper, not the Fortran daepack part).
ODES = {
    6: ["scikits-odes-core==3.0.0", "scikits-odes-sundials==3.0.0"],
    7: ["scikits-odes-core==3.1.1", "scikits-odes-sundials==3.1.1"],
}
ODES_META = {6: "scikits.odes==3.0.0", 7: "scikits.odes==3.1.1"}
SUNDIALS_HEADER_DIRS = ["/usr/include", "/usr/local/include"]


def log(msg: str) -> None:
    print(f"[setup_bgt] {msg}", flush=True)


def run(cmd: list[str], quiet: bool = True, env: dict | None = None) -> tuple[int, str]:
    log("$ " + " ".join(cmd))
    proc = subprocess.run(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        env=env,
    )
    if proc.returncode != 0 or not quiet:
        tail = "\n".join(proc.stdout.strip().splitlines()[-25:])
        if tail:
            print(tail, flush=True)
    return proc.returncode, proc.stdout


def spec_hash() -> str:
    text = json.dumps([CORE, ODES, ODES_META, sys.version_info[:2]], sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def venv_python(path: Path) -> Path:
    return path / "bin" / "python"


def sundials_major() -> tuple[int | None, str]:
    """Return (major, version string) of the installed SUNDIALS headers, or (None, reason)."""
    extra = os.environ.get("SUNDIALS_INST")
    dirs = ([str(Path(extra) / "include")] if extra else []) + SUNDIALS_HEADER_DIRS
    for d in dirs:
        cfg = Path(d) / "sundials" / "sundials_config.h"
        if cfg.is_file():
            m = re.search(r'#define\s+SUNDIALS_VERSION\s+"([0-9.]+)', cfg.read_text())
            if m:
                return int(m.group(1).split(".")[0]), m.group(1)
    return None, "SUNDIALS headers (sundials/sundials_config.h) not found"


def try_apt_sundials() -> str:
    if not shutil.which("apt-get"):
        return "no apt-get on this machine"
    if os.geteuid() != 0:
        return "not root, cannot apt-get install libsundials-dev"
    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    code, _ = run(["apt-get", "update", "-qq"], env=env)
    if code != 0:
        return "apt-get update failed"
    code, _ = run(["apt-get", "install", "-y", "-qq", "libsundials-dev"], env=env)
    return "" if code == 0 else "apt-get install libsundials-dev failed"


def check_import(py: Path, stmt: str) -> tuple[bool, str]:
    proc = subprocess.run(
        [str(py), "-c", stmt], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True
    )
    return proc.returncode == 0, proc.stdout.strip()


def setup_sim(py: Path, allow_apt: bool) -> tuple[bool, str]:
    major, version = sundials_major()
    if major is None and allow_apt:
        log("SUNDIALS not found; trying apt-get install libsundials-dev (large)")
        why = try_apt_sundials()
        if why:
            return False, why
        major, version = sundials_major()
    if major is None:
        return False, version
    if major not in ODES:
        return False, f"SUNDIALS {version} has no matching scikits.odes pin (need 6.x or 7.x)"
    pip = [str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
    code, _ = run(pip + ODES[major])
    if code != 0:
        return False, f"building scikits-odes-sundials against SUNDIALS {version} failed"
    code, _ = run(pip + ["--no-deps", ODES_META[major]])
    if code != 0:
        return False, "installing scikits.odes failed"
    ok, out = check_import(py, "from scikits.odes.dae import dae")
    if not ok:
        return False, "scikits.odes installed but does not import: " + out[-200:]
    return True, f"scikits.odes IDA against SUNDIALS {version}"


def setup(path: Path, force: bool, sim: bool, allow_apt: bool) -> dict:
    status_file = path / STATUS_NAME
    if status_file.is_file() and not force:
        try:
            status = json.loads(status_file.read_text())
        except ValueError:
            status = {}
        if status.get("ok") and status.get("spec") == spec_hash() and venv_python(path).exists():
            log(f"reusing {path} (--force to rebuild it)")
            return status
    if force and path.exists():
        shutil.rmtree(path)

    status = {"ok": False, "spec": spec_hash(), "venv": str(path), "sim": False}
    if not venv_python(path).exists():
        log(f"creating venv {path}")
        path.parent.mkdir(parents=True, exist_ok=True)
        try:
            venv.EnvBuilder(with_pip=True, clear=True).create(path)
        except Exception as exc:  # noqa: BLE001 - report any failure as a skip reason
            status["reason"] = f"could not create venv: {exc}"
            return status
    py = venv_python(path)
    code, _ = run([str(py), "-m", "pip", "install", "--quiet", "--disable-pip-version-check"]
                  + CORE)
    if code != 0:
        status["reason"] = "pip install of BondGraphTools 0.4.6 and its pinned stack failed"
        _write(status_file, status)
        return status
    ok, out = check_import(py, "import BondGraphTools as b, sympy; print(b.version, "
                           "sympy.__version__)")
    if not ok:
        status["reason"] = "BondGraphTools does not import: " + out[-300:]
        _write(status_file, status)
        return status
    status["ok"] = True
    status["bgt_version"], status["sympy_version"] = out.splitlines()[-1].split()
    if sim:
        status["sim"], status["sim_reason"] = setup_sim(py, allow_apt)
    else:
        status["sim_reason"] = "simulation disabled with --no-sim"
    _write(status_file, status)
    return status


def _write(path: Path, status: dict) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(status, indent=2) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--venv", type=Path, default=DEFAULT_VENV, help="venv path")
    ap.add_argument("--force", action="store_true", help="recreate the venv from scratch")
    ap.add_argument("--no-sim", action="store_true", help="do not install scikits.odes")
    ap.add_argument("--no-apt", action="store_true",
                    help="never apt-get install libsundials-dev")
    args = ap.parse_args(argv)
    status = setup(args.venv.resolve(), args.force, not args.no_sim, not args.no_apt)
    if status.get("ok"):
        sim = "with simulation" if status.get("sim") else "WITHOUT simulation"
        log(f"BondGraphTools {status.get('bgt_version')} ready {sim}: "
            f"{status.get('sim_reason', '')}")
    else:
        log("BondGraphTools peer NOT available: " + status.get("reason", "unknown"))
    print(json.dumps(status), flush=True)
    return 0 if status.get("ok") else 1


if __name__ == "__main__":
    sys.exit(main())
