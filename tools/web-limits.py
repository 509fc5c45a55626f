"""Rewrite the tables of documented input ranges in docs/viewer.md and docs/paint.md from the apps'
``limits()`` (tests/test_web_limits.py fails when a table and its app disagree).

    python tools/web-limits.py
"""

from pathlib import Path

from scatterlab.paint.server import limits as paint_limits
from scatterlab.viewer.server import limits as viewer_limits
from scatterlab.webapp import LIMITS_BEGIN as BEGIN, LIMITS_END as END, limits_table

DOCS = Path(__file__).resolve().parent.parent / "docs"


def rewrite(path: Path, table: str) -> None:
    text = path.read_text(encoding="utf-8")
    head, _, rest = text.partition(BEGIN)
    _, _, tail = rest.partition(END)
    path.write_text(f"{head}{BEGIN}\n{table}{END}{tail}", encoding="utf-8")


if __name__ == "__main__":
    rewrite(DOCS / "viewer.md", limits_table(viewer_limits()))
    rewrite(DOCS / "paint.md", limits_table(paint_limits()))
