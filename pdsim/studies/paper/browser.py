"""The report as a reader sees it: :func:`check_page` opens an HTML page in headless Chromium and tells
whether every image loaded and whether the page logged an error, which no parse of the HTML can tell
(a figure whose data URL is cut short, a script that throws, a file the page links to and that is not there).

The browser is driven with Playwright pointed at Debian's own ``chromium`` (``executable_path``), because
that needs one Debian package and no driver of matching version, and Playwright itself reports uncaught
exceptions, failed requests and full-page screenshots, where Selenium needs a log-preference and CDP calls.

Neither is a dependency of pdsim: Playwright is in the ``test`` extra and is imported only when a page is
checked; ``./run test`` installs Chromium (``apt-get install --no-install-recommends chromium``).
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

from pdsim.errors import PdsimError, shorten

CHROMIUM_NAMES = ("chromium", "chromium-browser")
"""The names Chromium's executable has on Debian and Ubuntu, looked for on PATH in this order."""

SHOWN_URL = 120
"""Characters of a URL an error quotes: the report's images are data URLs of a megabyte."""


class BrowserMissing(PdsimError):
    """The browser library or the browser itself is not installed; the message says which, and how to
    install it."""


@dataclass(frozen=True)
class PageCheck:
    """What a headless browser saw of one page."""

    images_total: int
    images_loaded: int
    """``<img>`` elements that are ``complete`` with a ``naturalWidth`` above zero."""
    console_errors: list[str]
    """Console messages of type error, uncaught exceptions and failed requests, in the order they came."""
    title: str
    broken_images: list[str]
    """The ``src`` (shortened) of each image that did not load, to say which."""
    sections: dict = None
    """Height in pixels of each ``<h2>`` section (from its heading to the next, or the page's end), by its
    heading's text: how far a reader scrolls past it."""


def _chromium() -> str:
    """Chromium's executable: ``$PDSIM_CHROMIUM`` if set, else the first of :data:`CHROMIUM_NAMES` on PATH."""
    named = os.environ.get("PDSIM_CHROMIUM")
    if named:
        if not (os.path.isfile(named) and os.access(named, os.X_OK)):
            raise BrowserMissing(f"PDSIM_CHROMIUM={named} is not an executable file: point it at Chromium, or "
                                 "unset it to use the chromium on PATH")
        return named
    for name in CHROMIUM_NAMES:
        found = shutil.which(name)
        if found:
            return found
    raise BrowserMissing("no Chromium found (looked for " + ", ".join(CHROMIUM_NAMES) + " on PATH): install it "
                         "with 'apt-get install --no-install-recommends chromium' (./run test does), or point "
                         "PDSIM_CHROMIUM at one")


_SECTIONS = """() => {
    const heads = Array.from(document.querySelectorAll('h2'));
    const top = el => el.getBoundingClientRect().top + window.scrollY;
    const end = document.documentElement.scrollHeight;
    return heads.map((h, i) => [h.textContent, Math.round((i + 1 < heads.length ? top(heads[i + 1]) : end) - top(h))]);
}"""

_IMAGES = """() => Array.from(document.images, img => ({
    src: img.currentSrc || img.getAttribute('src') || '',
    loaded: img.complete && img.naturalWidth > 0,
}))"""


def check_page(page: Path, screenshot: Path | None = None, width: int = 1200, timeout_s: float = 60.0,
               screenshot_height: int | None = None) -> PageCheck:
    """Open ``page`` (a local HTML file) in headless Chromium ``width`` pixels wide, wait for its load event,
    and count its images and errors; with ``screenshot``, also save a full-page PNG there (its top
    ``screenshot_height`` pixels only, if given).

    Raises :class:`BrowserMissing` when Playwright or Chromium is not installed, and FileNotFoundError
    when ``page`` is not a file. A browser that is there and fails is Playwright's own error."""
    page = Path(page).resolve()
    if not page.is_file():
        raise FileNotFoundError(f"no page to check: {page}")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise BrowserMissing("the Python package playwright is not installed: pip install playwright "
                             "(it is in pdsim's test extra, pip install -e '.[test]'; ./run setup installs it)"
                             ) from exc
    executable = _chromium()
    errors: list[str] = []
    with sync_playwright() as playwright:
        # root cannot use Chromium's sandbox; the page is our own file
        browser = playwright.chromium.launch(executable_path=executable, headless=True, args=["--no-sandbox"],
                                             timeout=timeout_s * 1000)
        try:
            tab = browser.new_page(viewport={"width": width, "height": 800})
            tab.set_default_timeout(timeout_s * 1000)
            tab.on("console", lambda msg: errors.append(f"console error: {msg.text}") if msg.type == "error" else None)
            tab.on("pageerror", lambda exc: errors.append(f"uncaught exception: {exc}"))
            tab.on("requestfailed", lambda req: errors.append(
                f"request failed: {shorten(req.url, SHOWN_URL)} ({req.failure})"))
            tab.goto(page.as_uri(), wait_until="load")
            images = tab.evaluate(_IMAGES)
            sections = dict(tab.evaluate(_SECTIONS))
            title = tab.title()
            if screenshot is not None:
                screenshot = Path(screenshot)
                screenshot.parent.mkdir(parents=True, exist_ok=True)
                if screenshot_height is None:
                    tab.screenshot(path=str(screenshot), full_page=True)
                else:  # the top of the page only (what a reader sees first), for the docs
                    tab.screenshot(path=str(screenshot), full_page=True,
                                   clip={"x": 0, "y": 0, "width": width, "height": screenshot_height})
        finally:
            browser.close()
    return PageCheck(title=title, images_total=len(images), images_loaded=sum(img["loaded"] for img in images),
                     console_errors=errors,
                     broken_images=[shorten(img["src"], SHOWN_URL) for img in images if not img["loaded"]],
                     sections=sections)
