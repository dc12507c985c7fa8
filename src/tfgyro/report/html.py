"""A self-contained HTML report: figures embedded as PNG data, no network, printable.

`Report` collects sections (headings, paragraphs, tables, figures) and `write` renders one HTML
file under a temporary name, renamed when complete (a half-written report never looks complete).
"""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

from ..io import atomic_path

STYLE = """
body { font-family: -apple-system, 'Segoe UI', Roboto, Helvetica, Arial, sans-serif; max-width: 1100px;
       margin: 2em auto; padding: 0 1em; color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; margin-bottom: 0.2em; } h2 { border-bottom: 1px solid #ccc; margin-top: 1.8em; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: right; }
th { background: #f2f2f2; } td.name, th.name { text-align: left; }
figure { margin: 1em 0; page-break-inside: avoid; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #555; } .meta { color: #666; font-size: 0.9em; }
@media print { body { max-width: none; } h2 { page-break-after: avoid; } }
"""


LOAD_CHECK = """<script>
window.addEventListener('load', function () {
  var sizes = Array.prototype.map.call(document.images, function (im) { return im.naturalWidth + 'x' + im.naturalHeight; });
  document.body.setAttribute('data-figures', sizes.join(','));
});
</script>"""
"""Records each figure's decoded size on the page once loaded (a browser check reads it; no network)."""


def pyplot():
    """Return matplotlib's pyplot on the Agg backend (no display), imported on first use."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def figure_png(fig, dpi: int = 110) -> bytes:
    """Return a matplotlib figure as PNG bytes (the figure is closed)."""
    import matplotlib.pyplot as plt

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    plt.close(fig)
    return buffer.getvalue()


class Report:
    """An HTML report under construction."""

    def __init__(self, title: str, subtitle: str = ""):
        self.title, self.subtitle = title, subtitle
        self.parts: list[str] = []

    def heading(self, text: str) -> None:
        """Add a section heading."""
        self.parts.append(f"<h2>{html.escape(text)}</h2>")

    def paragraph(self, text: str) -> None:
        """Add a paragraph of text."""
        self.parts.append(f"<p>{html.escape(text)}</p>")

    def table(self, header: list[str], rows: list[list], table_id: str = "") -> None:
        """Add a table (the first column left-aligned, as names)."""
        ident = f' id="{html.escape(table_id)}"' if table_id else ""
        head = "".join(f'<th class="{"name" if i == 0 else ""}">{html.escape(str(h))}</th>' for i, h in enumerate(header))
        body = "".join("<tr>" + "".join(f'<td class="{"name" if i == 0 else ""}">{html.escape(str(c))}</td>'
                                          for i, c in enumerate(row)) + "</tr>" for row in rows)
        self.parts.append(f"<table{ident}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")

    def figure(self, png: bytes, caption: str) -> None:
        """Add a PNG figure with its caption, embedded."""
        data = base64.b64encode(png).decode("ascii")
        self.parts.append(f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{data}">'
                          f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def write(self, path: str | Path) -> None:
        """Write the page atomically: a half-written report never looks complete."""
        page = (f'<!DOCTYPE html><html lang="en"><head><meta charset="utf-8"><title>{html.escape(self.title)}</title>'
                f"<style>{STYLE}</style></head><body><h1>{html.escape(self.title)}</h1>"
                f'<p class="meta">{html.escape(self.subtitle)}</p>' + "\n".join(self.parts) + LOAD_CHECK +
                "</body></html>\n")
        with atomic_path(Path(path)) as tmp:
            tmp.write_text(page, encoding="utf-8")
