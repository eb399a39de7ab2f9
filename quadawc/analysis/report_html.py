"""``quadawc report --html``: a sweep report's tables and figures as one self-contained page.

:func:`write_report_html` reads what :func:`quadawc.analysis.report.report` wrote into its
folder, ``summary.md`` (headings, paragraphs, lists and Markdown tables) and the PNG
figures, and writes ``report.html`` beside them: the tables as HTML tables sortable by a
click on a column's heading (numbers sort as numbers; a small inline script), the figures
inlined as data URIs. It depends on the files only, not on how ``report`` makes them, so
the page follows whatever the report writes.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

__all__ = ["write_report_html", "markdown_to_html"]

_SORT_SCRIPT = """
document.querySelectorAll("table.sortable").forEach(function (table) {
  table.querySelectorAll("th").forEach(function (th, column) {
    th.title = "click to sort";
    th.addEventListener("click", function () {
      var body = table.tBodies[0], rows = Array.from(body.rows);
      var up = th.dataset.order !== "up";
      table.querySelectorAll("th").forEach(function (h) { delete h.dataset.order; });
      th.dataset.order = up ? "up" : "down";
      function key(row) {
        var text = row.cells[column] ? row.cells[column].textContent.trim() : "";
        var number = parseFloat(text.replace(/[%,]/g, ""));
        return isNaN(number) ? text.toLowerCase() : number;
      }
      rows.sort(function (a, b) {
        var x = key(a), y = key(b);
        if (typeof x !== typeof y) { x = String(x); y = String(y); }
        return (x < y ? -1 : x > y ? 1 : 0) * (up ? 1 : -1);
      });
      rows.forEach(function (row) { body.appendChild(row); });
    });
  });
});
"""


def _inline(text: str) -> str:
    """Markdown's inline marks that summary.md uses: **bold**, *italic*, `code`."""
    text = html.escape(text)
    text = re.sub(r"`([^`]+)`", r"<code>\1</code>", text)
    text = re.sub(r"\*\*([^*]+)\*\*", r"<b>\1</b>", text)
    return re.sub(r"(?<![\w*])\*([^*]+)\*(?!\w)", r"<i>\1</i>", text)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def markdown_to_html(markdown: str) -> str:
    """The subset of Markdown that the report writes, as HTML; every table sortable."""
    out: list[str] = []
    lines = markdown.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        stripped = line.strip()
        if not stripped:
            i += 1
        elif stripped.startswith("#"):
            level = min(len(stripped) - len(stripped.lstrip("#")), 6)
            out.append(f"<h{level}>{_inline(stripped[level:].strip())}</h{level}>")
            i += 1
        elif stripped.startswith("|"):
            block = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                block.append(lines[i])
                i += 1
            head, rows = _cells(block[0]), [_cells(r) for r in block[1:]
                                            if not re.fullmatch(r"\|?[\s:|-]+\|?", r.strip())]
            out.append("<table class='sortable'><thead><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head)
                       + "</tr></thead><tbody>"
                       + "".join("<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in r) + "</tr>" for r in rows)
                       + "</tbody></table>")
        elif re.match(r"[-*] ", stripped):
            items = []
            while i < len(lines) and re.match(r"\s*[-*] ", lines[i]):
                items.append(f"<li>{_inline(lines[i].strip()[2:])}</li>")
                i += 1
            out.append("<ul>" + "".join(items) + "</ul>")
        else:
            paragraph = []
            while i < len(lines) and lines[i].strip() and not re.match(r"\s*(#|\||[-*] )", lines[i]):
                paragraph.append(lines[i].strip())
                i += 1
            out.append(f"<p>{_inline(' '.join(paragraph))}</p>")
    return "\n".join(out)


def write_report_html(folder: str | Path, path: str | Path | None = None) -> Path:
    """Write ``report.html`` (or ``path``) from the report in ``folder``; returns its path.

    Raises a ValueError when ``folder`` holds no ``summary.md`` (not a report folder).
    """
    folder = Path(folder)
    summary = folder / "summary.md"
    if not summary.is_file():
        raise ValueError(f"{folder}: no summary.md: not a folder written by quadawc report")
    body = markdown_to_html(summary.read_text(encoding="utf-8"))
    figures = []
    for png in sorted(folder.glob("*.png")):
        data = base64.b64encode(png.read_bytes()).decode("ascii")
        figures.append(f"<figure><img alt='{html.escape(png.stem)}' src='data:image/png;base64,{data}'>"
                       f"<figcaption>{html.escape(png.name)}</figcaption></figure>")
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>quadawc report: {html.escape(folder.name)}</title>
<style>
body {{ font-family: system-ui, sans-serif; margin: 16px 24px; color: #222; max-width: 1400px; }}
table {{ border-collapse: collapse; font-size: 13px; margin: 10px 0 18px; }}
th, td {{ border-bottom: 1px solid #ddd; padding: 3px 10px; text-align: right; }}
th:first-child, td:first-child {{ text-align: left; }}
th {{ cursor: pointer; background: #f4f4f4; user-select: none; }}
th[data-order=up]::after {{ content: " \\25B2"; }}
th[data-order=down]::after {{ content: " \\25BC"; }}
figure {{ display: inline-block; margin: 8px; vertical-align: top; }}
img {{ max-width: 100%; height: auto; border: 1px solid #eee; }}
figcaption {{ font-size: 12px; color: #555; }}
</style></head><body>
{body}
<h2>Figures</h2>
{''.join(figures)}
<script>{_SORT_SCRIPT}</script>
</body></html>
"""
    target = Path(path) if path is not None else folder / "report.html"
    target.write_text(page, encoding="utf-8")
    return target
