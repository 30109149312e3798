"""The report kit: inline text, autoescaping, errors that name the template or figure,
atomic writes, single-file pages, and the figure helper (units, early stops, CSVs)."""

from __future__ import annotations

import base64
import os
import re
import tokenize
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import featherbond.report as report_pkg
from featherbond.report.kit import (
    Cell,
    FigureCard,
    Page,
    ReportError,
    Rich,
    Span,
    Table,
    nav,
    render,
    render_page,
    spans,
    write_atomic,
)
from featherbond.report.plotkit import (
    Series,
    check_units,
    draw,
    mark_incomplete,
    new_figure,
    save_figure,
    series_table,
)

REPORT_SRC = Path(report_pkg.__file__).parent


@dataclass
class DemoPage(Page):
    """A page as a new report (fly, control) would define it."""

    paragraphs: list[str] = field(default_factory=list)
    table: Table | None = None
    figures: list[FigureCard] = field(default_factory=list)


DEMO = """{% extends "base.html" %}
{% block content %}
<section id="text">{{ ui.paragraphs(page.paragraphs) }}</section>
{% if page.table %}<section id="table">{{ ui.table(page.table) }}</section>{% endif %}
<section id="figures">{{ ui.figures(page.figures) }}</section>
{% endblock %}
"""


def _templates(tmp_path: Path, **files: str) -> Path:
    d = tmp_path / "templates"
    d.mkdir(exist_ok=True)
    for name, text in files.items():
        (d / name.replace("_", ".")).write_text(text, encoding="utf-8")
    return d


def _figure(out: Path, stem: str = "demo") -> FigureCard:
    fig, ax = new_figure()
    ax[0, 0].plot([0.0, 1.0], [0.0, 2.0])
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("height (m)")
    df = pd.DataFrame({"height_m": [0.0, 2.0]}, index=pd.Index([0.0, 1.0], name="t_s"))
    return save_figure(fig, out, stem, {stem: df}, title="Demo")


# -- inline text ----------------------------------------------------------------------------
def test_rich_text_is_split_into_bold_code_sub_sup_and_link_spans() -> None:
    got = spans(Rich("**z** of `body.z`, z_{GMS} / x^{2} in [sizes](#sizes)."))
    assert got == [Span("b", "z"), Span("text", " of "), Span("code", "body.z"),
                   Span("text", ", z"), Span("sub", "GMS"), Span("text", " / x"),
                   Span("sup", "2"), Span("text", " in "), Span("a", "sizes", "#sizes"),
                   Span("text", ".")]


def test_plain_text_is_never_parsed() -> None:
    assert spans("**not bold** and `x`") == [Span("text", "**not bold** and `x`")]


def test_a_multiplication_star_is_not_italic() -> None:
    assert [s.kind for s in spans(Rich("2 * n and 3 * m"))] == ["text"]


# -- rendering ------------------------------------------------------------------------------
def test_a_new_report_is_a_template_over_base_and_a_data_object(tmp_path: Path) -> None:
    tpl = _templates(tmp_path, demo_html=DEMO)
    card = _figure(tmp_path)
    page = DemoPage(title="Demo", heading="A demo report", nav=nav(("text", "text")),
                    paragraphs=[Rich("**bold** and `code`")], figures=[card],
                    table=Table(["a", "b"], [["1", Cell("2", note="two")]], ["n", "n"]))
    text = render("demo.html", page, tmp_path, search_path=[tpl])
    assert "<title>Demo</title>" in text and "<h1>A demo report</h1>" in text
    assert "<b>bold</b> and <code>code</code>" in text
    assert 'href="#text"' in text and 'id="figure-demo"' in text
    assert 'src="demo.png"' in text and 'href="demo.csv"' in text
    assert '<span class="muted">two</span>' in text


def test_markup_in_data_is_escaped(tmp_path: Path) -> None:
    page = Page(title="<x>", heading="<script>alert(1)</script>",
                lines=[Rich("**<i>no</i>**"), "a & b"])
    text = render("base.html", page, tmp_path)
    assert "<script>alert(1)" not in text
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "<b>&lt;i&gt;no&lt;/i&gt;</b>" in text and "a &amp; b" in text


def test_a_template_syntax_error_names_the_template_and_keeps_the_old_page(
        tmp_path: Path) -> None:
    tpl = _templates(tmp_path, broken_html='{% extends "base.html" %}{% block content %}'
                                           '{% if %}{% endblock %}')
    target = tmp_path / "index.html"
    target.write_text("the old page", encoding="utf-8")
    with pytest.raises(ReportError, match=r"broken\.html.*line 1") as err:
        render_page("broken.html", Page(title="t", heading="h"), target, search_path=[tpl])
    assert err.value.template == "broken.html"
    assert target.read_text(encoding="utf-8") == "the old page"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", "templates"]


def test_an_undefined_value_in_a_template_names_the_template(tmp_path: Path) -> None:
    tpl = _templates(tmp_path, typo_html='{% extends "base.html" %}{% block content %}\n'
                                         '\n{{ page.no_such_field }}{% endblock %}')
    with pytest.raises(ReportError, match=r"'typo\.html', line 3.*no_such_field"):
        render_page("typo.html", Page(title="t", heading="h"), tmp_path / "p.html",
                    search_path=[tpl])
    assert not (tmp_path / "p.html").exists()


def test_an_unknown_template_is_named(tmp_path: Path) -> None:
    with pytest.raises(ReportError, match="fly.html"):
        render("fly.html", Page(title="t", heading="h"), tmp_path)


def test_a_missing_figure_file_names_the_figure_and_writes_nothing(tmp_path: Path) -> None:
    tpl = _templates(tmp_path, demo_html=DEMO)
    card = _figure(tmp_path, "fig99")
    (tmp_path / "fig99.svg").unlink()
    with pytest.raises(ReportError, match=r"figure 'fig99'.*fig99\.svg") as err:
        render_page("demo.html", DemoPage(title="t", heading="h", figures=[card]),
                    tmp_path / "index.html", search_path=[tpl])
    assert err.value.figure == "fig99"
    assert not (tmp_path / "index.html").exists()


def test_a_link_in_text_to_a_missing_file_is_an_error(tmp_path: Path) -> None:
    page = Page(title="t", heading="h", lines=[Rich("see [the data](data.json)")])
    with pytest.raises(ReportError, match="data.json"):
        render("base.html", page, tmp_path)
    (tmp_path / "data.json").write_text("{}", encoding="utf-8")
    assert 'href="data.json"' in render("base.html", page, tmp_path)


def test_single_file_inlines_images_and_linked_files_as_data_uris(tmp_path: Path) -> None:
    tpl = _templates(tmp_path, demo_html=DEMO)
    card = _figure(tmp_path)
    text = render("demo.html", DemoPage(title="t", heading="h", figures=[card]), tmp_path,
                  single_file=True, search_path=[tpl])
    src = re.search(r'<img src="data:image/png;base64,([^"]+)"', text)
    assert src is not None
    assert base64.b64decode(src.group(1)) == (tmp_path / "demo.png").read_bytes()
    csv = re.search(r'href="data:text/csv;base64,([^"]+)" download="demo.csv"', text)
    assert csv is not None
    assert base64.b64decode(csv.group(1)) == (tmp_path / "demo.csv").read_bytes()
    assert 'src="demo.png"' not in text and 'href="demo.svg"' not in text


def test_write_atomic_replaces_the_file_and_leaves_no_temporary(tmp_path: Path) -> None:
    target = tmp_path / "index.html"
    target.write_text("old", encoding="utf-8")
    write_atomic(target, "new")
    assert target.read_text(encoding="utf-8") == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["index.html"]


def test_a_failed_rename_keeps_the_old_page_and_removes_the_temporary(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "index.html"
    target.write_text("old", encoding="utf-8")

    def fail(src: str, dst: str) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, "new")
    assert target.read_text(encoding="utf-8") == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["index.html"]


# -- the figure helper ----------------------------------------------------------------------
def test_save_figure_writes_png_svg_and_the_csv_of_its_series(tmp_path: Path) -> None:
    card = _figure(tmp_path)
    assert (card.png, card.svg, card.csv) == ("demo.png", "demo.svg", ["demo.csv"])
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<svg" in (tmp_path / "demo.svg").read_text(encoding="utf-8")[:2000]
    df = pd.read_csv(tmp_path / "demo.csv", index_col=0)
    assert df.index.name == "t_s" and df["height_m"].tolist() == [0.0, 2.0]


def test_an_axis_without_a_unit_fails_naming_the_figure_and_writes_nothing(
        tmp_path: Path) -> None:
    fig, ax = new_figure()
    ax[0, 0].plot([0, 1], [0, 1])
    ax[0, 0].set_xlabel("time (s)")
    ax[0, 0].set_ylabel("height")
    with pytest.raises(ReportError, match=r"figure 'nounit'.*y axis.*'height'"):
        save_figure(fig, tmp_path, "nounit")
    assert list(tmp_path.iterdir()) == []


def test_shared_and_categorical_axes_need_no_label_of_their_own() -> None:
    fig, ax = new_figure(2, 1, sharex=True)
    ax[0, 0].plot([0, 1], [0, 1])
    ax[0, 0].set_ylabel("a (m)")
    ax[1, 0].plot([0, 1], [1, 0])
    ax[1, 0].set_ylabel("b (N)")
    ax[1, 0].set_xlabel("time (s)")
    check_units(fig, "shared")  # the top panel takes its x unit from the bottom one
    bars = Figure()
    b = bars.subplots()
    b.barh([0, 1], [1.0, 2.0])
    b.set_yticks([0, 1], ["gust length", "area fraction"])
    b.set_xlabel("mitigation (%)")
    check_units(bars, "tornado")
    b.set_xlabel("mitigation")
    with pytest.raises(ReportError, match="tornado"):
        check_units(bars, "tornado")


def test_a_run_that_stopped_early_is_drawn_to_its_last_point_with_its_status() -> None:
    t = np.linspace(0.0, 0.6, 7)
    stopped = Series("without GMS", "z_m", t, t ** 2, "#c0392b", status=1,
                     status_text="diverged", t_end=1.5)
    full = Series("with GMS", "z_gms_m", np.linspace(0, 1.5, 16), np.zeros(16), "#1f5fa8",
                  t_end=1.5)
    fig, ax = new_figure()
    a = ax[0, 0]
    draw(a, stopped)
    draw(a, full)
    mark_incomplete(fig, [stopped, full])
    line = a.get_lines()[0]
    assert line.get_xdata()[-1] == pytest.approx(0.6)  # not padded to the end
    cross = a.get_lines()[1]
    assert cross.get_marker() == "X" and cross.get_xdata()[0] == pytest.approx(0.6)
    texts = [x.get_text() for x in a.texts]
    assert "diverged: stopped at t = 0.6 s" in texts
    assert "diverged" in fig.get_suptitle()
    assert a.get_xlim()[1] == pytest.approx(1.515)  # the intended span stays visible
    table = series_table([stopped, full])
    assert table["z_m"].dropna().index.max() == pytest.approx(0.6)
    assert table.loc[table.index > 0.6, "z_m"].isna().all()


# -- the rule ---------------------------------------------------------------------------------
MARKUP = re.compile(r"<\s*/?\s*(html|head|body|section|div|span|table|thead|tbody|tr|td|th|"
                    r"img|figure|figcaption|a|b|i|p|ul|li|h\d|code|sub|sup|br|nav|header|"
                    r"footer|main|script|style)\b[^>]*>|&[a-z]+;", re.I)


@pytest.mark.parametrize("source", sorted(REPORT_SRC.glob("*.py")), ids=lambda p: p.name)
def test_no_markup_is_built_in_the_report_python_code(source: Path) -> None:
    found = []
    with source.open("rb") as fh:
        for tok in tokenize.tokenize(fh.readline):
            if tok.type == tokenize.STRING and MARKUP.search(tok.string):
                found.append((tok.start[0], MARKUP.search(tok.string).group(0)))
    assert found == [], f"markup in {source.name} (belongs in a template): {found}"


def test_html_py_stays_well_under_300_lines() -> None:
    n = len((REPORT_SRC / "html.py").read_text(encoding="utf-8").splitlines())
    assert n < 260, n


def test_the_templates_are_package_data() -> None:
    names = {p.name for p in (REPORT_SRC / "templates").iterdir()}
    assert {"base.html", "blocks.html", "reproduce.html", "sweep.html", "style.css",
            "check.js"} <= names
    text = (REPORT_SRC.parents[2] / "pyproject.toml").read_text(encoding="utf-8")
    assert "report/templates/*.html" in text and "jinja2" in text


def test_the_page_references_no_other_host(tmp_path: Path) -> None:
    text = render("base.html", Page(title="t", heading="h"), tmp_path)
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", text)
    assert "<style>" in text and "<script>" in text
    assert "@import" not in text
