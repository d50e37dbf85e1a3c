"""Screenshots of a ``hsv reproduce`` report.html in headless Chromium, to look at it.

Usage: ``python scripts/screenshot_report.py REPORT_HTML OUT_DIR [--width 1280] [--height 1800]
[--pages N]``.  Chromium (Debian package ``chromium``: ``apt-get install -y chromium``) renders
the page once at full height (``report_full.png``) and the page is cut into ``--height`` tall
pieces (``report_01.png``, ...) that an image viewer shows at readable size.  Each run uses a new
temporary profile and no network services.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from html.parser import HTMLParser
from pathlib import Path

CHROMIUM_CANDIDATES = ("chromium", "chromium-browser", "google-chrome")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def find_chromium() -> str:
    for name in CHROMIUM_CANDIDATES:
        path = shutil.which(name)
        if path:
            return path
    sys.exit("no Chromium found: apt-get update && apt-get install -y chromium")


class _Height(HTMLParser):
    """A rough page height [px] at ``width``: text lines, table rows and images (aspect from PNG)."""

    def __init__(self, width):
        super().__init__()
        self.width, self.px = width, 0

    def handle_starttag(self, tag, attrs):
        if tag == "img":
            import base64
            import struct

            src = dict(attrs).get("src", "")
            if src.startswith("data:image/png;base64,"):
                head = base64.b64decode(src.split(",", 1)[1][:64] + "==")
                w, h = struct.unpack(">II", head[16:24])
                self.px += int(min(self.width, 1024) * h / w) + 40
        elif tag in ("tr", "h1", "h2", "li"):
            self.px += 34

    def handle_data(self, data):
        self.px += 24 * (len(data) // 120)


def screenshot(html: Path, png: Path, width: int, height: int) -> None:
    with tempfile.TemporaryDirectory(prefix="hsv-chromium-") as profile:
        cmd = [
            find_chromium(),
            *FLAGS,
            f"--user-data-dir={profile}",
            f"--screenshot={png}",
            f"--window-size={width},{height}",
            html.resolve().as_uri(),
        ]
        subprocess.run(cmd, check=True, capture_output=True, timeout=180)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("html", type=Path)
    ap.add_argument("out_dir", type=Path)
    ap.add_argument("--width", type=int, default=1280)
    ap.add_argument("--height", type=int, default=1800, help="height of each piece [px]")
    ap.add_argument("--full-height", type=int, default=None, help="page height [px] (default: estimated)")
    args = ap.parse_args(argv)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    est = _Height(args.width)
    est.feed(args.html.read_text())
    full_h = args.full_height or max(est.px + 2000, args.height)
    full = args.out_dir / "report_full.png"
    screenshot(args.html, full, args.width, full_h)
    from PIL import Image

    img = Image.open(full)
    # trim the blank bottom (the height estimate is generous)
    bbox = Image.eval(img.convert("L"), lambda v: 255 - v).getbbox()
    if bbox:
        img = img.crop((0, 0, img.width, min(img.height, bbox[3] + 40)))
    img.save(full)
    written = [full]
    for i, top in enumerate(range(0, img.height, args.height), start=1):
        piece = args.out_dir / f"report_{i:02d}.png"
        img.crop((0, top, img.width, min(img.height, top + args.height))).save(piece)
        written.append(piece)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
