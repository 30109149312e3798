"""Check the built wheel and sdist: every file of the package is in both.

Usage::

    python .ci/check_dist.py DIST_DIR

Every file that git tracks under ``src/featherbond`` (modules and data alike) must be in
the wheel under ``featherbond/`` and in the sdist; the sdist must also carry the
examples, the docs and the tests. Exits 1 naming each missing file.
"""

from __future__ import annotations

import subprocess
import sys
import tarfile
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def tracked(prefix: str) -> list[str]:
    out = subprocess.run(["git", "-C", str(ROOT), "ls-files", prefix], check=True,
                         capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if line]


def main(dist: Path) -> int:
    wheels = sorted(dist.glob("featherbond-*.whl"))
    sdists = sorted(dist.glob("featherbond-*.tar.gz"))
    if len(wheels) != 1 or len(sdists) != 1:
        print(f"check_dist: expected one wheel and one sdist in {dist}, found "
              f"{[p.name for p in wheels + sdists]}")
        return 1
    with zipfile.ZipFile(wheels[0]) as z:
        in_wheel = set(z.namelist())
    with tarfile.open(sdists[0]) as t:
        top = sdists[0].name[: -len(".tar.gz")]
        in_sdist = {n.removeprefix(top + "/") for n in t.getnames()}
    missing = []
    package = tracked("src/featherbond")
    for f in package:
        if f.removeprefix("src/") not in in_wheel:
            missing.append(f"wheel: {f}")
    for f in package + tracked("examples") + tracked("docs") + tracked("tests"):
        if f not in in_sdist:
            missing.append(f"sdist: {f}")
    for m in missing:
        print(f"check_dist: missing from the {m}")
    data = [f for f in package if not f.endswith(".py")]
    print(f"check_dist: {wheels[0].name}: {len(package)} package files ({len(data)} data "
          f"files) present; {sdists[0].name}: {len(in_sdist)} entries; "
          f"{len(missing)} missing")
    return 1 if missing else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    sys.exit(main(Path(sys.argv[1])))
