"""Full-page Chromium screenshots of report folders at 1024, 1400 and 1920 px wide, and a check that each page fits.

    .venv/bin/python docs/screenshots/take.py reports/demo reports/demo-ao

writes ``docs/screenshots/<folder name>-<width>.png`` for each folder's
index.html (name a folder ``PATH=NAME`` to name its screenshots NAME) and
prints, per page and width, the document's scrollWidth against its
clientWidth, the figures whose content is cut in a scroll box and the
figures that stick out of their card. It exits 1 where a page does not fit.
The PNGs are reduced to a 256-colour palette, which keeps a full page to a
few hundred KB. Needs playwright and a Chromium (``--chromium``, default
``/usr/bin/chromium``); tests/test_html_report.py checks the same layout.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from PIL import Image

WIDTHS = (1024, 1400, 1920)
HEIGHT = 900
HERE = Path(__file__).resolve().parent
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update", "--disable-sync",
        "--no-first-run"]  # fmt: skip

#: What does not fit, as tests/test_html_report.py measures it: {scroll: [scrollWidth, clientWidth],
#: clipped: [figures whose content overflows them], outside: [figures and images past their card's content box]}.
MEASURE = """() => {
  const root = document.documentElement;
  const inner = e => { const r = e.getBoundingClientRect(), s = getComputedStyle(e);
    return {left: r.left + parseFloat(s.borderLeftWidth) + parseFloat(s.paddingLeft),
            right: r.right - parseFloat(s.borderRightWidth) - parseFloat(s.paddingRight)}; };
  const name = e => (e.querySelector('img') || e).getAttribute('src') || e.tagName.toLowerCase();
  const clipped = [], outside = [];
  for (const e of document.querySelectorAll('figure, figure img')) {
    if (e.tagName === 'FIGURE' && (e.scrollWidth > e.clientWidth || e.scrollHeight > e.clientHeight)) clipped.push(name(e));
    // a glance map shows through its .map-only clip, which hides the legend to its right: the clip is what must fit
    const box = (e.closest('.map-only') || e).getBoundingClientRect(), card = inner(e.closest('section.result, main'));
    if (box.left < card.left - 0.5 || box.right > card.right + 0.5) outside.push(name(e));
  }
  return {scroll: [root.scrollWidth, root.clientWidth], clipped, outside};
}"""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", help="report folders (PATH or PATH=NAME), each with an index.html")
    parser.add_argument("--out", type=Path, default=HERE, help="where the screenshots go [default: docs/screenshots]")
    parser.add_argument("--widths", default=",".join(map(str, WIDTHS)), help="viewport widths in px [default: %(default)s]")
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args(argv)

    from playwright.sync_api import sync_playwright

    widths = [int(w) for w in args.widths.split(",")]
    args.out.mkdir(parents=True, exist_ok=True)
    failed = False
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=args.chromium, args=ARGS)
        try:
            for spec in args.folders:
                path, _, name = spec.partition("=")
                folder = Path(path).resolve()
                name = name or folder.name
                for width in widths:
                    page = browser.new_page(viewport={"width": width, "height": HEIGHT})
                    page.goto((folder / "index.html").as_uri(), wait_until="load")
                    fit = page.evaluate(MEASURE)
                    shot = args.out / f"{name}-{width}.png"
                    page.screenshot(path=str(shot), full_page=True)
                    page.close()
                    _shrink(shot)
                    bad = fit["scroll"][0] > fit["scroll"][1] or fit["clipped"] or fit["outside"]
                    failed |= bool(bad)
                    print(f"{'FAIL' if bad else 'ok  '} {name} {width}: scrollWidth {fit['scroll'][0]} / clientWidth {fit['scroll'][1]}, "
                          f"clipped {fit['clipped'] or 'none'}, outside its card {fit['outside'] or 'none'}; {shot} "
                          f"({shot.stat().st_size // 1024} KB)")
        finally:
            browser.close()
    return 1 if failed else 0


def _shrink(path: Path) -> None:
    """The screenshot as a 256-colour palette PNG, without dithering (flat page colours stay flat)."""
    with Image.open(path) as image:
        small = image.convert("RGB").quantize(256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(path, optimize=True)


if __name__ == "__main__":
    sys.exit(main())
