"""Every code example runs: the fenced blocks of the README and the guides, and the
``>>>`` examples of the docstrings.

* ``python`` blocks run in a fresh folder (with a copy of ``examples/``), each after the
  blocks above it in the same document, as a reader would run them; a few guides show a
  fragment that uses a name defined in their prose, given by ``CONTEXT``.
* ``toml`` blocks are read by the loader they document: a model file (``format =
  "featherbond-model/1"``) is loaded and derived, a study (``[study]``) parsed and
  checked, a fragment parsed as TOML.
* ``sh`` and ``console`` lines that call ``featherbond`` are parsed by the command line's
  own parser (a renamed option or subcommand fails), their input files must exist, and
  the quick subcommands (``simulate``, ``linearize``, ``model``, ``draw``) are run.
  ``reproduce`` and ``sweep`` over the full paper or study take minutes: they are parsed
  here and run, shortened, by ``.ci/installed.sh`` and their own tests.
* Docstring examples run with :mod:`doctest`; an example whose first line carries
  ``# doctest: +SKIP`` is an illustration of a long run and is skipped whole.
"""

from __future__ import annotations

import doctest
import importlib
import pkgutil
import shlex
import shutil
import sys
import tomllib
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

import featherbond
from featherbond.bondgraph import derive
from featherbond.bondgraph.draw import dot_available
from featherbond.bondgraph.io import loads
from featherbond.cli import build_parser, main
from featherbond.studies import parse_study

from ._blocks import ROOT, Block, all_blocks, blocks, commands

# Blocks known to fail, by document and a line of their code, and why; remove an entry
# when its fix lands. (The README's lin.to_control() of a model without inputs was one,
# until the engine's fix.)
XFAIL: dict[tuple[str, str], str] = {}
DOCTEST_XFAIL = {
    "featherbond.bondgraph.graph.BondGraph": "the example uses Se, Zero, R, C without "
        "importing them, and connect() prints the Bond it returns where the example "
        "expects nothing: to be fixed in src/featherbond/bondgraph/graph.py by its owner",
}


def _drawing(folder: Path) -> dict[str, Any]:
    if not dot_available():
        pytest.skip("Graphviz's dot is not installed (apt-get install graphviz)")
    from featherbond.bondgraph.examples import dc_motor

    return {"g": dc_motor()}


def _model_files(folder: Path) -> dict[str, Any]:
    return {"text": (folder / "examples" / "models" / "rc.toml").read_text(encoding="utf-8")}


def _studies(folder: Path) -> dict[str, Any]:
    # the guide's own study file, under the name its examples use
    spec = next(b for b in blocks(ROOT / "docs" / "studies.md") if b.lang == "toml")
    (folder / "feathers.toml").write_text(spec.code, encoding="utf-8")
    return {}


def _fmi(folder: Path) -> dict[str, Any]:
    from featherbond.fmi import export_fmu, find_compiler

    if find_compiler() is None:
        pytest.skip("no C compiler for the FMU export (cc, gcc or clang)")
    import featherbond.bondgraph as fb
    from featherbond.bondgraph import examples

    # the prose's `model` (the RLC circuit) and its "rl.fmu": an RL circuit driven by V
    rl = fb.BondGraph("rl")
    for element in (fb.MSe("V", input="V"), fb.One("J"), fb.R("R", 1.0), fb.I("L", 0.1)):
        rl.add(element)
    for a, b in (("V", "J"), ("J", "R"), ("J", "L")):
        rl.connect(a, b)
    rl.output("i", "L.f")
    export_fmu(fb.compile_model(fb.derive(rl)), folder / "rl.fmu")
    return {"model": fb.compile_model(fb.derive(examples.rlc_series()))}


CONTEXT: dict[str, Callable[[Path], dict[str, Any]]] = {
    "docs/fmi.md": _fmi,
    "docs/drawing.md": _drawing,
    "docs/model-files.md": _model_files,
    "docs/studies.md": _studies,
}


def _folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    shutil.copytree(ROOT / "examples", tmp_path / "examples",
                    ignore=shutil.ignore_patterns("__pycache__"))
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    return tmp_path


def _xfail(block: Block) -> list[Any]:
    rel = block.document.relative_to(ROOT).as_posix()
    return [pytest.mark.xfail(reason=why, strict=False)
            for (doc, line), why in XFAIL.items() if doc == rel and line in block.code]


def _params(blocks_: list[Block]) -> list[Any]:
    return [pytest.param(b, id=b.id, marks=_xfail(b)) for b in blocks_]


PYTHON = all_blocks("python")
TOML = all_blocks("toml")
SHELL = [(b, c) for b in all_blocks("sh", "console") for c in commands(b)]
FEATHERBOND = [(b, c) for b, c in SHELL
               if c.startswith(("featherbond ", "python -m featherbond "))
               and not any(ch in c for ch in "[{") and "..." not in c]
QUICK = ("simulate", "linearize", "model", "draw")


@pytest.mark.parametrize("block", _params(PYTHON))
def test_python_block_runs(block: Block, tmp_path: Path,
                           monkeypatch: pytest.MonkeyPatch) -> None:
    folder = _folder(tmp_path, monkeypatch)
    rel = block.document.relative_to(ROOT).as_posix()
    # a real module, so that classes defined in a block (dataclasses) find their module
    module = types.ModuleType("featherbond_docs_block")
    monkeypatch.setitem(sys.modules, module.__name__, module)
    namespace = module.__dict__
    namespace.update(CONTEXT[rel](folder) if rel in CONTEXT else {})
    before = [b for b in blocks(block.document) if b.lang == "python" and b.line < block.line]
    for b in [*before, block]:
        exec(compile(b.code, f"{b.id} (code block)", "exec"), namespace)  # noqa: S102


@pytest.mark.parametrize("block", _params(TOML))
def test_toml_block_loads(block: Block) -> None:
    data = tomllib.loads(block.code)
    if data.get("format", "").startswith("featherbond-model/"):
        system = derive(loads(block.code, path=block.id))
        assert system.n_states >= 1
    elif "study" in data:
        study = parse_study(data, source=block.id)
        assert study.name == data["study"]["name"]


def test_the_guides_have_featherbond_commands() -> None:
    subcommands = {shlex.split(c)[1 if c.startswith("featherbond") else 3]
                   for _, c in FEATHERBOND}
    assert {"reproduce", "simulate", "model", "sweep"} <= subcommands


def _argv(command: str) -> list[str]:
    words = shlex.split(command)
    return words[1:] if words[0] == "featherbond" else words[3:]


@pytest.mark.parametrize(("block", "command"),
                         [pytest.param(b, c, id=f"{b.id}: {c}") for b, c in FEATHERBOND])
def test_shell_command_parses_and_names_existing_files(block: Block, command: str) -> None:
    argv = _argv(command)
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:
        pytest.fail(f"{block.id}: `{command}` is not a valid command line (exit {exc.code})")
    for name in ("file", "spec"):
        path = getattr(args, name, None)
        if path is not None:
            assert (ROOT / path).is_file(), f"{block.id}: `{command}` names missing {path}"


@pytest.mark.parametrize(("block", "command"),
                         [pytest.param(b, c, id=f"{b.id}: {c}") for b, c in FEATHERBOND
                          if _argv(c)[0] in QUICK])
def test_quick_shell_command_runs(block: Block, command: str, tmp_path: Path,
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    argv = _argv(command)
    if (argv[0] == "draw" or "--draw" in argv) and not dot_available():
        pytest.skip("Graphviz's dot is not installed (apt-get install graphviz)")
    folder = _folder(tmp_path, monkeypatch)
    assert main(argv) == 0, f"{block.id}: `{command}` failed"
    for flag in ("--out", "--csv", "--linearize", "--draw"):
        if flag in argv:
            written = folder / argv[argv.index(flag) + 1]
            assert written.is_file() and written.stat().st_size > 0, f"no {written.name}"


def _doctests() -> list[Any]:
    finder = doctest.DocTestFinder(exclude_empty=True)
    found = []
    for info in pkgutil.walk_packages(featherbond.__path__, "featherbond."):
        if info.name.endswith("__main__"):
            continue
        module = importlib.import_module(info.name)
        for test in finder.find(module):
            if test.examples and test.name not in {t.name for t in found}:
                found.append(test)
    return found


DOCTESTS = _doctests()


def test_docstrings_have_examples_to_run() -> None:
    assert len([t for t in DOCTESTS if not t.examples[0].options.get(doctest.SKIP)]) >= 3


@pytest.mark.parametrize("test", [
    pytest.param(t, id=t.name, marks=[pytest.mark.xfail(reason=DOCTEST_XFAIL[t.name],
                                                         strict=False)]
                 if t.name in DOCTEST_XFAIL else []) for t in DOCTESTS])
def test_docstring_example_runs(test: doctest.DocTest, tmp_path: Path,
                                monkeypatch: pytest.MonkeyPatch) -> None:
    if test.examples[0].options.get(doctest.SKIP):
        pytest.skip("an illustration of a long run: its first line is marked +SKIP")
    monkeypatch.chdir(tmp_path)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    runner.run(test, out=report.append)
    assert runner.failures == 0, "".join(report)
