"""The HTML report opened in a real headless Chromium: every figure loads, nothing logs an error, and the
page is one long full-page screenshot; and a page with a broken image and a throwing script is caught.

Skipped, naming what is missing, only when Playwright or Chromium is not installed (``./run test``
installs both); a browser that is there and fails is a failure.
"""

from __future__ import annotations

import struct
from pathlib import Path

import pytest

from pdsim.studies.paper.browser import BrowserMissing, PageCheck, check_page


@pytest.fixture
def report_page(regenerated_report) -> Path:
    """The report the test opens: regenerated from the shipped bundle by this very code."""
    return regenerated_report[0] / "report.html"


def checked(page: Path, **options) -> PageCheck:
    try:
        return check_page(page, **options)
    except BrowserMissing as missing:
        pytest.skip(f"no headless browser: {missing}")


def png_size(path: Path) -> tuple[int, int]:
    """(width, height) from a PNG's signature and IHDR chunk; fails on anything else."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR", f"{path} is not a PNG"
    return struct.unpack(">II", head[16:24])


@pytest.mark.slow
def test_the_report_loads_every_image_without_an_error(tmp_path, report_page):
    page = report_page
    assert page.is_file(), f"no report at {page}"
    shot = tmp_path / "report.png"
    check = checked(page, screenshot=shot, width=1200)
    assert check.title.strip(), "the report has no title"
    assert check.images_total >= 5, f"{check.images_total} images in the report"
    assert check.images_loaded == check.images_total, f"images that did not load: {check.broken_images}"
    assert check.console_errors == []
    assert shot.stat().st_size > 0
    width, height = png_size(shot)
    assert width == 1200 and height > width, f"the screenshot is {width}x{height}, not the full page"
    # the state points are folded, a table per confinement and frequency (unfolded: 12,000 pixels)
    assert "State points" in check.sections and check.sections["State points"] < 1500, check.sections


@pytest.mark.slow
def test_a_broken_image_and_a_throwing_script_are_caught(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text('<!doctype html><html><head><title>broken</title></head><body>'
                    '<img src="missing.png" alt="missing">'
                    '<script>throw new Error("boom")</script></body></html>')
    check = checked(page)
    assert check.images_total == 1 and check.images_loaded == 0
    assert check.broken_images and check.broken_images[0].endswith("missing.png")
    assert any("boom" in error for error in check.console_errors), check.console_errors
    assert any("missing.png" in error for error in check.console_errors), check.console_errors


def test_without_a_browser_the_error_says_what_to_install(tmp_path, monkeypatch):
    page = tmp_path / "empty.html"
    page.write_text("<!doctype html><title>empty</title>")
    monkeypatch.delenv("PDSIM_CHROMIUM", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path))  # no chromium on it
    with pytest.raises(BrowserMissing, match="install"):
        check_page(page)
    monkeypatch.setenv("PDSIM_CHROMIUM", str(tmp_path / "no-such-chromium"))
    with pytest.raises(BrowserMissing, match="no-such-chromium|playwright"):
        check_page(page)
