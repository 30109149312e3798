"""The report kit: plain data objects, Jinja2 templates and one way to write a page.

Every report (``featherbond reproduce``, ``featherbond sweep`` and those to come) is a
template in ``featherbond/report/templates/`` that extends ``base.html`` and is fed one
plain data object, a subclass of :class:`Page`. The report layer fills the object with
values; the templates hold every tag. Nothing in Python builds markup.

Text fields typed :class:`Rich` may carry a small inline syntax, parsed into
:class:`Span` objects and turned into tags by the templates (so autoescaping stays on
for everything):

=================  =========================
``**bold**``       bold
``*italic*``       italic
```code```         code
``_{sub}``         subscript
``^{sup}``         superscript
``[text](href)``   a link (``#id`` inside the page, or a file next to it)
=================  =========================

Plain ``str`` fields are shown as they are (escaped). :func:`render_page` renders a template
and writes it atomically (a temporary file in the same directory, then a rename), optionally
with every referenced file inlined as a data URI (``single_file=True``).

Examples
--------
>>> from featherbond.report.kit import Page, Provenance, render_page  # doctest: +SKIP
>>> page = Page(title="t", heading="A report", provenance=Provenance.now(command="x"))
>>> render_page("base.html", page, "out/index.html")
"""

from __future__ import annotations

import base64
import datetime as _dt
import math
import mimetypes
import os
import re
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import jinja2
import numpy as np

from .. import __version__
from ..bondgraph.errors import BondGraphError

TEMPLATES = "templates"


class ReportError(BondGraphError):
    """A report could not be written: a template failed, or a file it shows is missing.

    Parameters
    ----------
    message : str
        What went wrong; names the template or the figure.
    template, figure : str, optional
        The template being rendered and the figure (or file) concerned.
    """

    def __init__(self, message: str, *, template: str = "", figure: str = "") -> None:
        super().__init__(message)
        self.template = template
        self.figure = figure


# -- data -----------------------------------------------------------------------------------
class Rich(str):
    """Text in the inline syntax of this module (bold, italic, code, sub/superscript,
    links); a plain ``str`` is shown verbatim."""


@dataclass(frozen=True)
class Span:
    """One piece of a :class:`Rich` text: ``kind`` is ``text``, ``b``, ``i``, ``code``,
    ``sub``, ``sup`` or ``a`` (then ``href`` is set)."""

    kind: str
    text: str
    href: str = ""


_INLINE = re.compile(r"\*\*(?P<bold>.+?)\*\*|\*(?P<italic>[^*\s][^*]*?)\*|`(?P<mono>[^`]+)`"
                     r"|_\{(?P<lower>[^}]*)\}|\^\{(?P<upper>[^}]*)\}"
                     r"|\[(?P<link>[^\]]+)\]\((?P<href>[^)\s]+)\)")
_KINDS = {"bold": "b", "italic": "i", "mono": "code", "lower": "sub", "upper": "sup",
          "link": "a"}


def spans(text: str) -> list[Span]:
    """Split a :class:`Rich` text into spans (a plain ``str`` is one text span)."""
    if not isinstance(text, Rich):
        return [Span("text", str(text))]
    out: list[Span] = []
    pos = 0
    for m in _INLINE.finditer(text):
        if m.start() > pos:
            out.append(Span("text", text[pos:m.start()]))
        group = next(g for g in _KINDS if m.group(g) is not None)
        out.append(Span(_KINDS[group], m.group(group), m.group("href") or ""))
        pos = m.end()
    if pos < len(text):
        out.append(Span("text", text[pos:]))
    return out


@dataclass
class Badge:
    """A coloured label; ``level`` is ``ok``, ``warn`` or ``bad``."""

    text: str
    level: str = "ok"
    title: str = ""

    @classmethod
    def for_status(cls, status: int | None, text: str, title: str = "") -> Badge:
        """The badge of a solver status (0 ok, 1 warn, anything else bad)."""
        return cls(text, "ok" if status == 0 else ("warn" if status == 1 else "bad"), title)


@dataclass
class Cell:
    """One table cell: text, an optional muted note below it, badges, a background shade
    (a CSS colour) and a bold flag."""

    text: str = ""
    note: str = ""
    badges: list[Badge] = field(default_factory=list)
    shade: str = ""
    bold: bool = False


@dataclass
class Table:
    """A table: column heads, rows of cells (a ``str`` is a cell with that text), one CSS
    class per column (``n`` right-aligns numbers) and one for the table."""

    columns: list[str]
    rows: list[list[Cell | str]]
    classes: list[str] = field(default_factory=list)
    kind: str = ""
    heading: str = ""


@dataclass
class HeadlineRow:
    """A row of the headline table: paper | ours | difference | how ours is computed.
    ``incomplete`` names the runs behind ``ours`` that did not finish."""

    quantity: str
    paper: str
    ours: str
    difference: str
    how: str
    incomplete: list[str] = field(default_factory=list)
    note: str = ""


@dataclass
class StatusRow:
    """A row of the solver-status table."""

    name: str
    what: str
    badge: Badge
    stopped: str = "—"
    points: str = "—"
    wall: str = "—"
    message: str = ""


@dataclass
class FigureCard:
    """A figure: its PNG (shown), SVG and CSV files (linked), caption and warnings."""

    id: str
    title: str
    png: str
    svg: str
    csv: list[str] = field(default_factory=list)
    caption: str = ""
    notes: list[str] = field(default_factory=list)
    wide: bool = False

    @property
    def files(self) -> list[str]:
        return [self.png, self.svg, *self.csv]


@dataclass
class NavLink:
    """An entry of the navigation bar: ``#id`` of a section and its label."""

    href: str
    label: str


@dataclass
class Provenance:
    """Where a page comes from: version, date, command, model sizes, timings."""

    version: str = __version__
    date: str = ""
    command: str = ""
    facts: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)

    @classmethod
    def now(cls, **kw: Any) -> Provenance:
        date = _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
        return cls(date=date, **kw)

    @property
    def total_s(self) -> float | None:
        """The ``total`` timing, if there is one."""
        return self.timings.get("total")


@dataclass
class Page:
    """What ``base.html`` shows around a report: title, header lines, provenance,
    navigation, red notes and the list of files written with the page."""

    title: str
    heading: str
    lines: list[str] = field(default_factory=list)
    provenance: Provenance = field(default_factory=Provenance.now)
    nav: list[NavLink] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    files: list[str] = field(default_factory=list)

    def figures_shown(self) -> list[FigureCard]:
        """Every :class:`FigureCard` among the page's fields (checked before rendering)."""
        out: list[FigureCard] = []
        for v in vars(self).values():
            items = v if isinstance(v, list) else [v]
            out += [x for x in items if isinstance(x, FigureCard)]
        return out


# -- numbers ------------------------------------------------------------------------------
DASH = "—"


def num(v: Any, digits: int = 3) -> str:
    """A number with ``digits`` significant digits, or an em dash for a missing value."""
    if v is None:
        return DASH
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    try:
        fv = float(v)
    except (TypeError, ValueError):
        return str(v)
    if not math.isfinite(fv):
        return DASH
    if fv != 0 and (abs(fv) >= 1e5 or abs(fv) < 1e-3):
        return f"{fv:.{digits}g}".replace("e", "\u2009e")
    return f"{fv:.{digits}g}" if abs(fv) < 10 ** digits else f"{fv:.0f}"


def pct(v: Any) -> str:
    """A small percentage (a deviation): two decimals, or ``< 0.01``."""
    if v is None or not math.isfinite(float(v)):
        return DASH
    return "< 0.01" if abs(float(v)) < 0.01 else f"{float(v):.2f}"


# -- rendering ------------------------------------------------------------------------------
class Assets:
    """Resolves the files a page references, relative to the page's directory: their
    names, or (``inline=True``) data URIs holding their bytes."""

    def __init__(self, root: Path, inline: bool = False) -> None:
        self.root = root
        self.inline = inline

    def __call__(self, name: str) -> str:
        path = self.root / name
        if not path.is_file():
            raise ReportError(f"file {name!r} referenced by the page is missing in "
                              f"{self.root}", figure=name)
        if not self.inline:
            return name
        mime = mimetypes.guess_type(name)[0] or "application/octet-stream"
        if name.endswith(".csv"):
            mime = "text/csv"
        return f"data:{mime};base64,{base64.b64encode(path.read_bytes()).decode('ascii')}"

    def link(self, href: str) -> str:
        """A link target: ``#id`` and absolute URLs as they are, a file through
        :meth:`__call__` (checked, and inlined on a single-file page)."""
        if href.startswith("#") or re.match(r"^[a-z][a-z0-9+.-]*:", href):
            return href
        return self(href)


def environment(search_path: Sequence[str | Path] = ()) -> jinja2.Environment:
    """The Jinja2 environment: the packaged templates (after ``search_path``, if given),
    autoescaping on, undefined names are errors."""
    loaders: list[jinja2.BaseLoader] = [jinja2.FileSystemLoader([str(p) for p in search_path])]
    loaders.append(jinja2.PackageLoader("featherbond.report", TEMPLATES))
    env = jinja2.Environment(loader=jinja2.ChoiceLoader(loaders),
                             autoescape=jinja2.select_autoescape(("html",), default=True),
                             undefined=jinja2.StrictUndefined, trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True)
    env.filters["spans"] = spans
    env.filters["num"] = num
    env.tests["cell"] = lambda x: isinstance(x, Cell)
    return env


def render(template: str, page: Page, root: str | Path = ".", *, single_file: bool = False,
           search_path: Sequence[str | Path] = ()) -> str:
    """The page as text.

    Raises
    ------
    ReportError
        Naming the template when it is missing or fails, naming the figure when one of
        its files is missing in ``root``.
    """
    root = Path(root)
    for fig in page.figures_shown():
        missing = [f for f in fig.files if not (root / f).is_file()]
        if missing:
            raise ReportError(f"figure {fig.id!r} ({fig.title}): {', '.join(missing)} "
                              f"missing in {root}", figure=fig.id)
    try:
        tpl = environment(search_path).get_template(template)
        return tpl.render(page=page, asset=Assets(root, single_file))
    except ReportError as exc:
        exc.template = exc.template or template
        raise
    except jinja2.TemplateNotFound as exc:
        raise ReportError(f"template {exc.name!r} not found (rendering {template!r})",
                          template=template) from None
    except jinja2.TemplateSyntaxError as exc:
        raise ReportError(f"template {exc.name or template!r}, line {exc.lineno}: {exc.message}",
                          template=exc.name or template) from None
    except jinja2.TemplateError as exc:
        where = _template_line(exc)
        raise ReportError(f"template {where or repr(template)} failed: "
                          f"{type(exc).__name__}: {exc}", template=template) from None


def _template_line(exc: BaseException) -> str:
    """``'name.html', line N`` of the innermost template frame of a rendering error."""
    found = ""
    tb = exc.__traceback__
    while tb is not None:
        name = tb.tb_frame.f_code.co_filename
        if name.endswith(".html"):
            found = f"{Path(name).name!r}, line {tb.tb_lineno}"
        tb = tb.tb_next
    return found


def write_atomic(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` to a temporary file next to ``path``, then rename it onto ``path``
    (a reader never sees half a file; on failure the old file is untouched)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    raw = data.encode("utf-8") if isinstance(data, str) else data
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(raw)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def render_page(template: str, page: Page, path: str | Path, *, single_file: bool = False,
                search_path: Sequence[str | Path] = ()) -> Path:
    """Render ``template`` with ``page`` and write it atomically to ``path`` (files the
    page references are resolved next to it). Returns the path.

    Parameters
    ----------
    template : str
        A template name (``reproduce.html``, ``sweep.html``, ...).
    page : Page
        The data object.
    path : path
        The page to write.
    single_file : bool
        Inline every referenced file (images, SVG, CSV, JSON) as a data URI, so the page
        is complete on its own.
    search_path : paths, optional
        Directories searched for templates before the packaged ones.
    """
    path = Path(path)
    text = render(template, page, path.parent, single_file=single_file,
                  search_path=search_path)
    return write_atomic(path, text)


def nav(*pairs: tuple[str, str]) -> list[NavLink]:
    """Navigation links from ``(id, label)`` pairs."""
    return [NavLink(f"#{i}", label) for i, label in pairs]


__all__ = ["DASH", "Assets", "Badge", "Cell", "FigureCard", "HeadlineRow", "NavLink", "Page",
           "Provenance", "ReportError", "Rich", "Span", "StatusRow", "Table",
           "environment", "nav", "num", "pct", "render", "render_page", "spans",
           "write_atomic"]
