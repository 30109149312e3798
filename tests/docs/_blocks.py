"""Fenced code blocks of the README and the guides (used by test_code_blocks.py)."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DOCUMENTS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md")),
             *sorted((ROOT / "docs" / "uav").glob("*.md"))]
FENCE = re.compile(r"^```([\w-]*)[^\n]*\n(.*?)^```[ \t]*$", re.S | re.M)


@dataclass(frozen=True)
class Block:
    document: Path
    line: int       # of the opening fence, 1-based
    lang: str
    code: str

    @property
    def id(self) -> str:
        return f"{self.document.relative_to(ROOT).as_posix()}:{self.line}"


def blocks(document: Path) -> list[Block]:
    text = document.read_text(encoding="utf-8")
    return [Block(document, text.count("\n", 0, m.start()) + 1, m.group(1).lower(),
                  m.group(2)) for m in FENCE.finditer(text)]


def all_blocks(*langs: str) -> list[Block]:
    return [b for d in DOCUMENTS for b in blocks(d) if b.lang in langs]


def commands(block: Block) -> list[str]:
    """The command lines of a sh/console block: ``$`` prompts and output lines dropped
    in console blocks, continuation lines joined, comments cut."""
    lines, out = block.code.splitlines(), []
    console = block.lang == "console"
    pending = ""
    for raw in lines:
        line = raw.rstrip()
        if console and not pending:
            if not line.startswith("$ "):
                continue  # program output
            line = line[2:]
        line = pending + line.strip()
        if line.endswith("\\"):
            pending = line[:-1] + " "
            continue
        pending = ""
        line = re.sub(r"\s+#.*$", "", line).strip()
        if line and not line.startswith("#"):
            out.append(line)
    return out
