"""Sphinx configuration of the featherbond documentation site (``make docs``).

Sphinx with numpydoc, MyST (the guides stay Markdown) and sphinx-gallery: the toolchain
of SciPy and python-control, whose docstring style featherbond follows. The site is
self-contained: no CDN, no remote fonts, no intersphinx (the build is offline), no
MathJax (equations are written as text or code in the guides).
"""

from __future__ import annotations

import importlib
import os
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))

import featherbond  # noqa: E402

try:  # the extensions below: the `docs` extra
    import myst_parser  # noqa: F401
    import numpydoc  # noqa: F401
    import pydata_sphinx_theme  # noqa: F401
    import sphinx_gallery  # noqa: F401
except ImportError as exc:
    raise ImportError(f"building the docs needs the 'docs' extra ({exc.name} is missing): "
                      "pip install -e '.[docs]', or run make docs") from None

# ---------------------------------------------------------------------------------------
# The API reference: one page per package, listing every name of its ``__all__``. A new
# package (flight, control, fmi) gets its page by adding one line here.
API_PACKAGES = [
    ("featherbond.bondgraph", "the bond-graph engine"),
    ("featherbond.gusts", "gusts and turbulence"),
    ("featherbond.uav", "the vehicle library"),
    ("featherbond.studies", "experiments, the paper's scenarios, sweeps"),
    ("featherbond.fmi", "FMU export (FMI 3.0 and 2.0)"),
    ("featherbond.flight", "the flying vehicle: strips, trim, modes, periodic orbits"),
    ("featherbond.control", "gust-load alleviation controllers: LQR, H2, a hybrid"),
]

project = "featherbond"
author = "featherbond developers"
copyright = "featherbond developers"
release = featherbond.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.doctest",
    "sphinx.ext.viewcode",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "README.md", "gallery/*.ipynb", "gallery/*.py",
                    "gallery/*.zip", "gallery/*.md5", "gallery/*.codeobj.json"]
templates_path = ["_templates"]

# MyST: the guides are GitHub-flavoured Markdown; headings get anchors for links.
myst_enable_extensions = ["colon_fence", "deflist"]
myst_heading_anchors = 3
suppress_warnings = ["myst.header"]  # generated pages start below level 1 in places

# autodoc / autosummary / numpydoc
autosummary_generate = True
autosummary_imported_members = True
autodoc_default_options = {"members": True, "undoc-members": True,
                           "inherited-members": False}
autodoc_typehints = "none"          # numpydoc's Parameters sections carry the types
numpydoc_show_class_members = False  # the class pages list their members themselves
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# Warnings are errors and every cross-reference must resolve (-n), but for these: the
# standard library (no intersphinx: the build is offline), and names that docstrings
# mention which are not public (in no package's ``__all__``), so have no page.
nitpick_ignore = [("py:func", "tomllib.loads"), ("py:class", "os.PathLike")]
nitpick_ignore_regex = [
    (r"py:.*", r"(.*\.)?_\w+"),  # private names
    (r"py:mod", r"featherbond\.\w+\.\w+"),  # submodules: their public names are documented
    (r"py:.*", r"(featherbond\.studies\.store\.)?make_record|DEFAULT_WORKER_ENV|FlatModel"
               r"|t_end|loads|control_name|Problem|dryden_discrete_model"
               r"|(featherbond\.uav\.feather\.)?feather_printed"),
]

# sphinx-gallery: each example runs at build time and its figures go on its page
sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples" / "gallery"),
    "gallery_dirs": "gallery",
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "within_subsection_order": "FileNameSortKey",
    "matplotlib_animations": False,
    "show_memory": False,
    "image_scrapers": ("matplotlib",),
    "reference_url": {},
    # the computation-times page loads jQuery and DataTables from a CDN: not written
    "write_computation_times": False,
}
os.environ.setdefault("MPLBACKEND", "Agg")

# HTML: pydata-sphinx-theme ships its fonts and scripts; nothing is fetched at view time.
html_theme = "pydata_sphinx_theme"
html_title = f"featherbond {release}"
html_static_path: list[str] = []
html_theme_options = {
    "navigation_with_keys": False,
    "header_links_before_dropdown": 3,
    "show_prev_next": True,
    "icon_links": [],
    "use_edit_page_button": False,
    "navbar_end": ["theme-switcher"],
}
html_show_sourcelink = False
html_copy_source = False


def _write_api_pages() -> None:
    """docs/api/<package>.rst for each of API_PACKAGES, from the package's ``__all__``."""
    out = HERE / "api"
    out.mkdir(exist_ok=True)
    index = ["API reference", "=============", "",
             "Every public name of each package (its ``__all__``), generated from the",
             "numpydoc docstrings.", "", ".. toctree::", "   :maxdepth: 1", ""]
    for package, what in API_PACKAGES:
        mod = importlib.import_module(package)
        names = list(getattr(mod, "__all__", []))
        title = f"``{package}``: {what}"
        lines = [title, "=" * len(title), "", f".. automodule:: {package}",
                 "   :no-members:", "", f".. currentmodule:: {package}", "",
                 ".. autosummary::", "   :toctree: generated", "   :nosignatures:", ""]
        lines += [f"   {n}" for n in names]
        text = "\n".join(lines) + "\n"
        page = out / f"{package.split('.')[-1]}.rst"
        if not page.exists() or page.read_text(encoding="utf-8") != text:
            page.write_text(text, encoding="utf-8")
        index.append(f"   {package.split('.')[-1]}")
    text = "\n".join(index) + "\n"
    page = out / "index.rst"
    if not page.exists() or page.read_text(encoding="utf-8") != text:
        page.write_text(text, encoding="utf-8")


_write_api_pages()


# A docstring may name an object by the module that defines it
# (``featherbond.uav.motor.motor``, ``featherbond.bondgraph.simulate.SimulationResult``);
# its page is under the public name (``featherbond.uav.motor``). Such a reference is sent
# to that page; a reference to an object that is not public stays a warning.
def _public_objects() -> dict[int, str]:
    out: dict[int, str] = {}
    for package, _ in API_PACKAGES:
        mod = importlib.import_module(package)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if callable(obj):  # functions and classes: one object, one identity
                out.setdefault(id(obj), f"{package}.{name}")
    return out


def _public_name(target: str) -> str | None:
    parts = target.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        break
    else:
        return None
    chain = []
    for attr in parts[i:]:
        obj = getattr(obj, attr, None)
        if obj is None:
            return None
        chain.append(obj)
    public = _public_objects()
    for k in range(len(chain) - 1, -1, -1):  # the deepest object that is public
        if id(chain[k]) in public:
            return ".".join([public[id(chain[k])], *parts[i + k + 1:]])
    return None


def _resolve_by_public_name(app, env, node, contnode):  # noqa: ANN001, ANN202
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "")
    public = _public_name(target) if target.startswith("featherbond.") else None
    if public is None or public == target:
        return None
    return env.get_domain("py").resolve_xref(env, node["refdoc"], app.builder,
                                             node["reftype"], public, node, contnode)


def setup(app):  # noqa: ANN001, ANN201
    app.connect("missing-reference", _resolve_by_public_name)
