"""The report as a reader first sees it, for docs/paper.md: opened in headless Chromium (as the test
suite's browser test does), checked, and the top of the page saved.

    .venv/bin/python docs/studies/report_screenshot.py [REPORT_DIR]

REPORT_DIR defaults to docs/results/report. Writes docs/results/report/screenshot.png (1200 px wide,
the first 1800 px of the page); exits 1 if an image did not load or the page logged an error.
"""

from __future__ import annotations

import sys
from pathlib import Path

from pdsim.studies.paper.browser import check_page

ROOT = Path(__file__).resolve().parents[2]


def main() -> int:
    report = Path(sys.argv[1]) if len(sys.argv) > 1 else ROOT / "docs" / "results" / "report"
    shot = ROOT / "docs" / "results" / "report" / "screenshot.png"
    check = check_page(report / "report.html", screenshot=shot, width=1200, screenshot_height=1800)
    print(f"{check.images_loaded} of {check.images_total} images loaded; {len(check.console_errors)} console "
          f"error(s); screenshot: {shot}")
    for error in check.console_errors:
        print(f"  {error}")
    return 0 if check.images_loaded == check.images_total and not check.console_errors else 1


if __name__ == "__main__":
    sys.exit(main())
