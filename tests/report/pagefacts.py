"""What a report page says, as sets that survive a change of markup: the numbers of each
section, the images, the links and the element ids (for before/after comparisons).

Timings (``1.23 s``) and the header (date, run time) change from run to run and are left
out; so are the timings section and the footer's image-check text.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser

NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:\u2009?e[-+]?\d+)?")
TIMING = re.compile(r"\d+(?:\.\d+)? s\b")
VOLATILE = {"header", "timings", "footer"}


class _Facts(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.section = "page"
        self.stack: list[str] = []
        self.text: dict[str, list[str]] = {}
        self.images: list[str] = []
        self.links: list[str] = []
        self.ids: list[str] = []
        self.skip = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        if tag in ("style", "script"):
            self.skip += 1
        if a.get("id"):
            self.ids.append(str(a["id"]))
        if tag in ("section", "header", "footer"):
            self.stack.append(self.section)
            self.section = str(a.get("id") or tag)
        if tag == "img" and a.get("src"):
            self.images.append(str(a["src"]))
        if tag == "a" and a.get("href"):
            self.links.append(str(a["href"]))

    def handle_endtag(self, tag: str) -> None:
        if tag in ("style", "script"):
            self.skip -= 1
        if tag in ("section", "header", "footer") and self.stack:
            self.section = self.stack.pop()

    def handle_data(self, data: str) -> None:
        if not self.skip:
            self.text.setdefault(self.section, []).append(data)


def page_facts(html: str) -> dict[str, list[str]]:
    """``numbers:<section>`` (sorted unique numbers of each stable section), ``images``,
    ``links`` and ``ids`` (sorted unique)."""
    p = _Facts()
    p.feed(html)
    out: dict[str, list[str]] = {}
    for sec, parts in p.text.items():
        if sec in VOLATILE:
            continue
        text = TIMING.sub(" ", " ".join(parts).replace("\u2212", "-"))
        out[f"numbers:{sec}"] = sorted(set(NUMBER.findall(text)))
    out["images"] = sorted(set(p.images))
    out["links"] = sorted(set(p.links))
    out["ids"] = sorted(set(p.ids))
    return out


VOLATILE_KEYS = {"wall_s", "timings", "timings_s", "figures"}


def fingerprint(headline: object) -> object:
    """``headline.json`` without what changes from run to run (timings): equal
    fingerprints mean the same numbers to show."""
    if isinstance(headline, dict):
        return {k: fingerprint(v) for k, v in headline.items() if k not in VOLATILE_KEYS}
    if isinstance(headline, list):
        return [fingerprint(v) for v in headline]
    return headline


class _Rows(HTMLParser):
    def __init__(self, section: str) -> None:
        super().__init__(convert_charrefs=True)
        self.want = section
        self.inside = 0
        self.rows: list[list[str]] = []
        self.cell: list[str] | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        if tag == "section":
            if self.inside:
                self.inside += 1
            elif dict(attrs).get("id") == self.want:
                self.inside = 1
        elif self.inside and tag == "tr":
            self.rows.append([])
        elif self.inside and tag == "td":
            self.cell = []

    def handle_endtag(self, tag: str) -> None:
        if tag == "section" and self.inside:
            self.inside -= 1
        elif tag == "td" and self.cell is not None:
            self.rows[-1].append(" ".join("".join(self.cell).split()))
            self.cell = None

    def handle_data(self, data: str) -> None:
        if self.cell is not None:
            self.cell.append(data)


def table_rows(html: str, section: str) -> list[list[str]]:
    """The text of the body cells of every table row in the section with id ``section``
    (header rows, which have no ``td``, are left out)."""
    p = _Rows(section)
    p.feed(html)
    return [r for r in p.rows if r]
