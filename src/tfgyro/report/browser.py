"""Headless Chromium for the reports: a page's DOM once loaded, and a page printed to PDF.

Chromium is found on PATH (Debian's ``chromium``). It runs without network access to anything but
the page (which is self-contained), with a throw-away profile, and is given virtual time so that
the page's embedded figures have decoded before the DOM is read or the page printed.
"""

from __future__ import annotations

import shutil
import subprocess
import tempfile
from pathlib import Path

from ..exceptions import TfgyroError
from ..io.files import atomic_path

__all__ = ["BrowserError", "chromium", "dump_dom", "print_pdf"]

FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--disable-quic", "--virtual-time-budget=10000")
"""The flags of every run: headless, no network of its own, a page given 10 s of virtual time."""
TIMEOUT_S = 120


class BrowserError(TfgyroError):
    """No Chromium, or a page it could not render or print."""


def chromium() -> str:
    """Return the path of Chromium (raises BrowserError naming the package to install)."""
    found = shutil.which("chromium") or shutil.which("chromium-browser") or shutil.which("google-chrome")
    if not found:
        raise BrowserError("headless Chromium is needed to print the report as PDF and was not found on PATH; "
                           "install it (Debian: apt-get install chromium) or leave out --pdf", parameter="pdf")
    return found


def _run(args: list[str], what: str) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="tfgyro-chromium-") as profile:
        try:
            return subprocess.run([chromium(), *FLAGS, f"--user-data-dir={profile}", *args], capture_output=True,
                                  text=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            raise BrowserError(f"Chromium did not finish {what} within {TIMEOUT_S} s") from None


def dump_dom(page: str | Path) -> str:
    """Return the DOM of an HTML file after it loaded and its scripts ran."""
    return _run(["--dump-dom", Path(page).resolve().as_uri()], "loading the page").stdout


def print_pdf(page: str | Path, pdf: str | Path) -> None:
    """Print an HTML file to PDF with its print style sheet (A4, no header or footer), atomically.

    Parameters
    ----------
    page : str or pathlib.Path
        The HTML file.
    pdf : str or pathlib.Path
        The PDF to write; a half-written PDF never looks complete.

    Raises
    ------
    BrowserError
        No Chromium, or no PDF came out.
    """
    pdf = Path(pdf)
    with atomic_path(pdf) as tmp:
        run = _run(["--no-pdf-header-footer", f"--print-to-pdf={tmp}", Path(page).resolve().as_uri()],
                   "printing the page")
        if not tmp.is_file() or tmp.stat().st_size == 0 or not tmp.read_bytes().startswith(b"%PDF"):
            detail = (run.stderr or "").strip().splitlines()[-1:] or ["no message"]
            raise BrowserError(f"Chromium printed no PDF of {page} ({detail[0]})", file=pdf)
