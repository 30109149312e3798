"""Check a built site: every internal link resolves and nothing comes from the network.

Usage::

    python docs/check_site.py docs/_build/html

For every HTML page: each relative ``href``/``src`` must name a file of the site, and a
``#fragment`` an ``id`` (or ``name``) on the target page; no ``<script>``, stylesheet,
image or font may load from an absolute URL (``http:``, ``https:``, ``//``), and no CSS
file of the site may ``@import`` or ``url()`` one. Links to other sites (``<a href>``)
are allowed: they are for the reader, and the page works without them. Exits 1 naming
each problem.
"""

from __future__ import annotations

import re
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

REMOTE = re.compile(r"^(?:[a-z][a-z0-9+.-]*:)?//", re.I)
CSS_URL = re.compile(r"""(?:@import\s+|url\()\s*['"]?([^'")\s]+)""", re.I)


class _Page(HTMLParser):
    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[tuple[str, str, str]] = []  # (tag, attribute, value)

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = {k: v for k, v in attrs if v is not None}
        for key in ("id", "name"):
            if key in a:
                self.ids.add(a[key])
        for key in ("href", "src"):
            if key in a:
                self.links.append((tag, key, a[key]))


def check(site: Path) -> list[str]:
    pages: dict[Path, _Page] = {}
    for html in sorted(site.rglob("*.html")):
        if html.relative_to(site).parts[0] == "_static":  # the theme's templates
            continue
        p = _Page()
        p.feed(html.read_text(encoding="utf-8"))
        pages[html.resolve()] = p
    problems = []
    for html, page in pages.items():
        rel = html.relative_to(site.resolve())
        for tag, attr, value in page.links:
            if value.startswith(("mailto:", "javascript:", "data:")):
                continue
            if REMOTE.match(value):
                if not (tag == "a" and attr == "href"):
                    problems.append(f"{rel}: <{tag} {attr}> loads {value} from the network")
                continue
            parts = urlsplit(value)
            if parts.scheme:
                problems.append(f"{rel}: <{tag} {attr}={value}> has scheme {parts.scheme}")
                continue
            target = (html.parent / unquote(parts.path)).resolve() if parts.path else html
            if target.is_dir():
                target = target / "index.html"
            if not target.is_file():
                problems.append(f"{rel}: <{tag} {attr}={value}>: no such file")
                continue
            frag = unquote(parts.fragment)
            if frag and target.suffix == ".html" and frag not in pages[target].ids:
                problems.append(f"{rel}: <{tag} {attr}={value}>: no #{frag} on "
                                f"{target.relative_to(site.resolve())}")
    for css in sorted(site.rglob("*.css")):
        for m in CSS_URL.finditer(css.read_text(encoding="utf-8", errors="replace")):
            if REMOTE.match(m.group(1)):
                problems.append(f"{css.relative_to(site)}: loads {m.group(1)} from the network")
    print(f"check_site: {len(pages)} pages, "
          f"{sum(len(p.links) for p in pages.values())} links; {len(problems)} problems")
    return problems


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    found = check(Path(sys.argv[1]))
    for line in found:
        print(f"check_site: {line}")
    sys.exit(1 if found else 0)
