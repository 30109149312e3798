"""The one browser check every report goes through in the tests (headless Chromium).

:func:`check_page` loads a page from its file, as a reader would, and reports:

* the images: how many, and which did not decode (the page's own onload script writes this
  into ``#img-check``; Chromium's ``--dump-dom`` prints the DOM after the load event);
* the console: every message the page logged (Chromium's ``--enable-logging=stderr``
  prints them without their level; our pages log nothing, so any message is an error);
* the links: every ``href`` and ``src`` of the loaded DOM that does not resolve: an
  ``#id`` without such an element, a relative file that does not exist next to the page,
  a ``data:`` URI that does not decode;
* the network: every reference to another host (a self-contained page has none).
"""

from __future__ import annotations

import base64
import binascii
import re
import shutil
import subprocess
import urllib.parse
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
MISSING = ("Chromium is not installed (apt-get install chromium, as .ci/run does): cannot "
           "check the report in a browser")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-extensions", "--disable-dev-shm-usage", "--mute-audio",
         "--enable-logging=stderr", "--v=0", "--virtual-time-budget=15000"]
CONSOLE = re.compile(r":CONSOLE[:(]\d+\)?\] \"(.*)\", source: (.*)$")


@dataclass
class PageCheck:
    """What :func:`check_page` found."""

    images: int = 0
    failed_images: list[str] = field(default_factory=list)
    image_check_ran: bool = False
    console: list[str] = field(default_factory=list)
    broken_links: list[str] = field(default_factory=list)
    external: list[str] = field(default_factory=list)
    links: int = 0

    @property
    def ok(self) -> bool:
        return (self.image_check_ran and not self.failed_images and not self.console
                and not self.broken_links and not self.external)


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.refs: list[str] = []
        self.check: dict[str, str] = {}
        self.in_check = False
        self.check_text = ""

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v or "" for k, v in attrs}
        if a.get("id"):
            self.ids.add(a["id"])
        for k in ("href", "src"):
            if a.get(k):
                self.refs.append(a[k])
        if a.get("id") == "img-check":
            self.check = a
            self.in_check = True

    def handle_endtag(self, tag: str) -> None:
        self.in_check = False

    def handle_data(self, data: str) -> None:
        if self.in_check:
            self.check_text += data


def _data_uri_ok(ref: str) -> bool:
    head, sep, payload = ref.partition(",")
    if not sep:
        return False
    if head.endswith(";base64"):
        try:
            return len(base64.b64decode(payload, validate=True)) > 0
        except (binascii.Error, ValueError):
            return False
    return True


def check_page(page: Path, profile: Path) -> PageCheck:
    """Load ``page`` in headless Chromium (profile directory ``profile``) and check it."""
    assert CHROMIUM is not None, MISSING
    cmd = [CHROMIUM, *FLAGS, f"--user-data-dir={profile}", "--dump-dom", page.as_uri()]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert proc.returncode == 0, f"chromium failed ({proc.returncode}): {proc.stderr[-2000:]}"
    out = PageCheck()
    for line in proc.stderr.splitlines():
        m = CONSOLE.search(line)
        if m:
            out.console.append(f"{m.group(1)} ({m.group(2)})")
    refs = _Refs()
    refs.feed(proc.stdout)
    if refs.check.get("data-ok") in ("true", "false"):
        out.image_check_ran = True
        out.images = int(refs.check.get("data-total", "0"))
        failed = int(refs.check.get("data-failed", "0"))
        names = refs.check_text.partition("failed to load: ")[2]
        out.failed_images = [n.strip() for n in names.split(",") if n.strip()][:failed] or \
            ["?"] * failed
    for ref in refs.refs:
        out.links += 1
        scheme = urllib.parse.urlsplit(ref).scheme
        if ref.startswith("#"):
            if urllib.parse.unquote(ref[1:]) not in refs.ids:
                out.broken_links.append(ref)
        elif scheme == "data":
            if not _data_uri_ok(ref):
                out.broken_links.append(ref[:60])
        elif scheme in ("http", "https") or ref.startswith("//"):
            out.external.append(ref)
        elif scheme in ("", "file"):
            target = urllib.parse.unquote(urllib.parse.urlsplit(ref).path)
            path = Path(target) if scheme == "file" else page.parent / target
            if not path.is_file():
                out.broken_links.append(ref)
        else:
            out.external.append(ref)
    return out
