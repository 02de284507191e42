"""`reports/index.html`: a bench's folder on one page that opens offline in any browser.

One source: the page is the folder's own Markdown (README.md with the machine and how the runs
were made, then the tables: TABLE_FILES, each where it exists) converted by Python-Markdown, so
no number on the page is formatted a second time; then every PNG of the folder, grouped by
problem. Images are embedded as base64 data URIs while the page stays within
EMBED_BUDGET_BYTES; past it they are linked as relative files of the same folder (still no
network). Every table sorts by a column on a click on its header (a few lines of inline
JavaScript, no library): numbers by value (thousands commas, signs, units after the number
allowed), then text; numbers are right-aligned.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

import markdown

from ..runs.outputs import write_atomic

#: The Markdown tables the page shows, in order, each where the folder has it.
TABLE_FILES = ("table2.md", "table3.md", "knot_only.md", "smoothness.md")
#: The page size up to which figures are embedded (the issue's limit for the page) [bytes].
EMBED_BUDGET_BYTES = 5_000_000

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 78em; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: left; }
td.number { text-align: right; }
th { background: #eef; cursor: pointer; user-select: none; }
th[aria-sort=ascending]::after { content: " \\25B2"; }
th[aria-sort=descending]::after { content: " \\25BC"; }
figure { display: inline-block; width: 47%; margin: 0.5em; vertical-align: top; }
figure img { width: 100%; border: 1px solid #ddd; }
figcaption { font-family: monospace; font-size: 0.85em; }
nav a { margin-right: 1em; }
"""

_SORT_SCRIPT = """
function cellValue(cell) {
  const text = cell.textContent.trim().replace(/,/g, '');
  if (text === 'inf') return Infinity;
  const number = text.match(/^[+-]?(\\d+\\.?\\d*|\\.\\d+)(e[+-]?\\d+)?/i);
  return number ? parseFloat(number[0]) : null;
}
document.querySelectorAll('table').forEach(table => {
  table.querySelectorAll('tbody td').forEach(cell => { if (cellValue(cell) !== null) cell.classList.add('number'); });
  const headers = table.querySelectorAll('thead th');
  headers.forEach((header, column) => header.addEventListener('click', () => {
    const ascending = header.getAttribute('aria-sort') !== 'ascending';
    headers.forEach(h => h.removeAttribute('aria-sort'));
    header.setAttribute('aria-sort', ascending ? 'ascending' : 'descending');
    const body = table.tBodies[0], sign = ascending ? 1 : -1;
    const rows = Array.from(body.rows);
    rows.sort((a, b) => {
      const x = cellValue(a.cells[column]), y = cellValue(b.cells[column]);
      if (x !== null && y !== null) return sign * (x - y);
      if (x !== null || y !== null) return x !== null ? -1 : 1;
      return sign * a.cells[column].textContent.localeCompare(b.cells[column].textContent);
    });
    rows.forEach(row => body.appendChild(row));
  }));
});
"""


def _figure_groups(out: Path, problems) -> list[tuple[str, list[Path]]]:
    """Every PNG of the folder once: (problem, its figures) per problem, then the rest; the
    paper's figures (fig*) first within a group."""
    pngs = sorted(out.glob("*.png"), key=lambda p: (not p.name.startswith("fig"), p.name))
    groups, taken = [], set()
    for name in problems:
        mine = [p for p in pngs if p.stem.endswith(f"_{name}") and p not in taken]
        taken.update(mine)
        groups.append((name, mine))
    rest = [p for p in pngs if p not in taken]
    return [(title, figures) for title, figures in groups + [("other figures", rest)] if figures]


def _img(png: Path, embed: bool) -> str:
    src = f"data:image/png;base64,{base64.b64encode(png.read_bytes()).decode()}" if embed else png.name
    name = html.escape(png.name)
    return f'<figure><img src="{src}" alt="{name}"><figcaption>{name}</figcaption></figure>'


def report_page_html(out: Path, problems, embed_budget_bytes: int = EMBED_BUDGET_BYTES) -> str:
    """The page of the folder `out` (README.md and TABLE_FILES that exist, its PNGs)."""
    out = Path(out)
    sources = [out / "README.md"] + [out / name for name in TABLE_FILES]
    text = "\n\n".join(path.read_text() for path in sources if path.exists())
    converter = markdown.Markdown(extensions=["tables", "toc"], extension_configs={"toc": {"baselevel": 2}})
    body = converter.convert(text)
    nav = " ".join(f'<a href="#{t["id"]}">{html.escape(t["name"])}</a>' for t in converter.toc_tokens)
    groups = _figure_groups(out, problems)
    head = (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>pathlife bench report</title>"
            f"<style>{_STYLE}</style></head><body>\n<h1>pathlife bench report</h1>\n<nav>{nav}"
            + "".join(f' <a href="#figures-{html.escape(name)}">figures: {html.escape(name)}</a>' for name, _ in groups)
            + f"</nav>\n{body}\n")
    size = len(head.encode())
    parts = [head]
    for name, figures in groups:
        parts.append(f'<h2 id="figures-{html.escape(name)}">Figures: {html.escape(name)}</h2>\n')
        for png in figures:
            embedded = _img(png, embed=True)
            fits = size + len(embedded) <= embed_budget_bytes
            parts.append(embedded if fits else _img(png, embed=False))
            size += len(parts[-1])
    parts.append(f"<script>{_SORT_SCRIPT}</script>\n</body></html>\n")
    return "".join(parts)


def write_report_page(out: Path, problems, embed_budget_bytes: int = EMBED_BUDGET_BYTES) -> Path:
    """out/index.html (report_page_html)."""
    page = report_page_html(out, problems, embed_budget_bytes)
    return write_atomic(Path(out) / "index.html", lambda tmp: tmp.write_text(page, encoding="utf-8"))
