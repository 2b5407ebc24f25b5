"""Screenshots of the demo's report and the learning report in headless Chromium, to look at them.

    python benchmarks/report_screenshots.py [--out DIR] [--demo DIR] [--matches 1] [--cycles 3000]

Runs `pylogmine demo` into DIR/demo (or reuses --demo, a folder a demo already wrote), then writes
DIR/report.png and DIR/learn.png (1400 px wide) and prints their paths with the page widths Chromium measured. A
page that scrolls sideways (a table or a line wider than the window) is reported, because that is clipped text.
The Debian package `chromium` provides the browser (`apt-get install -y chromium`).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import tempfile
from pathlib import Path

WIDTH, HEIGHT = 1400, 3000
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync", "--hide-scrollbars"]
#: the script Chromium runs on the page: the most pixels any box hides sideways (0: nothing clipped), the page itself
#: wider than the window or an element whose content overflows it (scrolled or cut off)
OVERFLOW_JS = ("let most = document.documentElement.scrollWidth - document.documentElement.clientWidth;"
               "for (const e of document.body.querySelectorAll('*')) {"
               "  if (getComputedStyle(e).overflowX !== 'visible' && e.clientWidth > 0)"
               "    most = Math.max(most, e.scrollWidth - e.clientWidth); }"
               "document.title = String(Math.max(0, most));")


def chromium() -> str | None:
    """The browser's executable, or None when it is not installed."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        if found := shutil.which(name):
            return found
    return None


def _run(browser: str, *args: str, height: int = HEIGHT) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="pylogmine-chromium-") as profile:
        return subprocess.run([browser, *FLAGS, f"--user-data-dir={profile}", f"--window-size={WIDTH},{height}",
                               *args], check=False, capture_output=True, text=True, timeout=120)


def screenshot(page: Path, png: Path, browser: str | None = None, height: int = HEIGHT) -> Path:
    """A WIDTH x `height` screenshot of the page's top."""
    browser = browser or chromium()
    if browser is None:
        raise RuntimeError("no chromium on PATH (apt-get install -y chromium)")
    png.parent.mkdir(parents=True, exist_ok=True)
    if png.exists():
        png.unlink()
    done = _run(browser, f"--screenshot={png}", page.resolve().as_uri(), height=height)
    if not png.exists():
        raise RuntimeError(f"chromium wrote no screenshot: {done.stderr.strip()[-400:]}")
    return png


def overflow(page: Path, browser: str | None = None) -> int:
    """Pixels of the page a WIDTH-pixel window hides sideways (text that a reader would have to scroll to).

    The page's DOM after a script that writes the measure into the title: Chromium's --dump-dom prints it.
    """
    browser = browser or chromium()
    if browser is None:
        raise RuntimeError("no chromium on PATH (apt-get install -y chromium)")
    with tempfile.TemporaryDirectory(prefix="pylogmine-page-") as tmp:
        probe = Path(tmp) / page.name
        text = page.read_text(encoding="utf-8")
        probe.write_text(text.replace("</body>", f"<script>{OVERFLOW_JS}</script></body>"), encoding="utf-8")
        done = _run(browser, "--dump-dom", probe.as_uri())
    start, end = done.stdout.find("<title>"), done.stdout.find("</title>")
    if start < 0 or end < 0:
        raise RuntimeError(f"chromium printed no page: {done.stderr.strip()[-400:]}")
    return int(done.stdout[start + len("<title>"):end])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path(tempfile.gettempdir()) / "pylogmine-screenshots")
    parser.add_argument("--demo", type=Path, help="a folder `pylogmine demo` already wrote (skips the run)")
    parser.add_argument("--matches", type=int, default=2)
    parser.add_argument("--cycles", type=int, default=6000)
    parser.add_argument("--height", type=int, default=HEIGHT, help="pixels of each page to capture")
    args = parser.parse_args()
    demo = args.demo
    if demo is None:
        from pylogmine.pipeline import run_demo

        demo = args.out / "demo"
        run_demo(demo, matches=args.matches, cycles=args.cycles)
    for page, name in ((demo / "report.html", "report.png"), (demo / "learn" / "report.html", "learn.png")):
        png = screenshot(page, args.out / name, height=args.height)
        extra = overflow(page)
        print(f"{png}  ({page}: {'fits the window' if extra == 0 else f'{extra} px wider than the window'})")


if __name__ == "__main__":
    main()
