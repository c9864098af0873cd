"""index.html: each result's previews and metrics, escaped data, and a page that renders in headless Chromium."""

import re
import shutil
from dataclasses import replace
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest
from markupsafe import escape

from hybrid.report.html import HTML_NAME, format_metric, group_previews, render_page, write_html_report
from hybrid.report.previews import save_image_png

CHROMIUM = shutil.which("chromium") or shutil.which("/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
PAGE_TAGS = {
    "html", "head", "meta", "link", "title", "style", "body", "header", "main", "div", "h1", "h2", "h3",
    "dl", "dt", "dd", "p", "code", "a", "table", "thead", "tbody", "tr", "th", "td", "section", "figure",
    "img", "figcaption", "em",
}  # fmt: skip


class _Page(HTMLParser):
    """The tags, attributes and images of a page, each image under the result section it is in."""

    def __init__(self, text):
        super().__init__()
        self.tags, self.attributes, self.images = set(), set(), {}
        self.section = self.heading = None
        self.in_heading = False
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        self.tags.add(tag)
        self.attributes |= set(attrs)
        if tag == "section":
            self.section = attrs.get("id")
        elif tag == "h3":
            self.in_heading = True
        elif tag == "img":
            self.images.setdefault(self.heading if self.section else None, []).append(attrs)

    def handle_endtag(self, tag):
        if tag == "section":
            self.section = self.heading = None
        elif tag == "h3":
            self.in_heading = False

    def handle_data(self, data):
        if self.in_heading:
            self.heading = data

    def sources(self, result):
        return [image["src"] for image in self.images.get(result, [])]


def _result(metrics, options=None):
    return {"options": options or {}, "metrics": metrics, "time_ms": {"wall": 1.5, "gpu": None, "source": "wall"}}


def _document(results, scene="tiny"):
    versions = {"hybrid": "0", "gl_renderer": "llvmpipe (test)"}
    return {"scene": scene, "resolution": [6, 4], "seed": 7, "versions": versions, "results": results}


def _pngs(folder, names):
    for name in names:
        save_image_png(folder / name, np.zeros((4, 6, 3)))
    return [folder / name for name in names]


def _write(folder, document, names):
    return _Page(write_html_report(folder, document, _pngs(folder, names)).read_text(encoding="utf-8"))


def test_previews_are_grouped_by_the_result_they_show():
    results = ["gbuffer", "truth:sun", "shadow_map:sun", "shadow_map:lamp", "ssao", "truth.ao", "truth.ao.cosine"]
    names = [
        "shadow_map.png", "shadow_map-sun.error_class.png", "shadow_map-sun.d.png", "shadow_map-lamp.d.png",
        "truth.png", "ssao.png", "truth.ao.png", "truth.ao.cosine.png", "stray.png",
    ]  # fmt: skip
    groups, unmatched = group_previews(results, names)
    assert groups["shadow_map:sun"] == {
        "image": "shadow_map.png",
        "error_class": "shadow_map-sun.error_class.png",
        "d": "shadow_map-sun.d.png",
    }
    assert groups["shadow_map:lamp"] == {"image": "shadow_map.png", "d": "shadow_map-lamp.d.png"}
    assert groups["truth:sun"] == {"image": "truth.png"}
    assert groups["ssao"] == {"image": "ssao.png"}
    assert groups["truth.ao"] == {"image": "truth.ao.png"}
    assert groups["truth.ao.cosine"] == {"image": "truth.ao.cosine.png"}
    assert groups["gbuffer"] == {}
    assert unmatched == ["stray.png"]


def test_each_result_shows_its_image_the_truth_and_its_maps(tmp_path):
    results = {
        "truth:sun": _result({"rays": 24}),
        "shadow_map:sun": _result({"misclassified": 0.25, "d_median": 1.23456}, {"size": 256}),
        "truth.ao.cosine": _result({"rays": 99}),
        "ssao": _result({"mae": 0.1}, {"truth": "truth.ao.cosine"}),
    }
    names = ["shadow_map.png", "shadow_map-sun.error_class.png", "shadow_map-sun.d.png", "truth.png",
             "ssao.png", "truth.ao.cosine.png", "extra.png"]  # fmt: skip
    page = _write(tmp_path, _document(results), names)
    assert page.sources("shadow_map:sun") == [
        "shadow_map.png", "truth.png", "shadow_map-sun.error_class.png", "shadow_map-sun.d.png"
    ]
    assert page.sources("ssao") == ["ssao.png", "truth.ao.cosine.png"]
    assert page.sources("truth:sun") == ["truth.png"]
    assert page.sources(None) == ["shadow_map-sun.error_class.png", "extra.png"]  # "At a glance", then "Other previews"
    for images in page.images.values():
        for image in images:
            assert image["alt"] and image["width"] == "6" and image["height"] == "4"


def test_metrics_are_formatted_fractions_as_percent_d_to_three_digits():
    assert format_metric("edge_aliasing", 0.012345) == "1.23 %"
    assert format_metric("unresolved_fraction", 0.5) == "50.00 %"
    assert format_metric("d_median", 1.23456) == "1.23"
    assert format_metric("d_p95", 0.000123456) == "0.000123"
    assert format_metric("d_p95", None) == "—"
    assert format_metric("d_p95", float("inf")) == "∞"
    assert format_metric("receivers", 5174) == "5,174"
    assert format_metric("meshes_not_closed", []) == "none"
    assert format_metric("mode_used", "zpass") == "zpass"


def test_data_is_escaped_in_text_attributes_and_links(tmp_path):
    hostile = '<script>alert("x")</script>&"\'#?'
    key = '<b onmouseover="x">&\'#?:sun'  # a file name too, so no "/"
    results = {key: _result({hostile: 0.5}, {hostile: hostile}) | {"time_ms": {"wall": 1.0, "source": hostile}}}
    document = _document(results, scene=hostile)
    document["versions"]["gl_renderer"] = hostile
    stem = key.replace(":", "-")
    page = _write(tmp_path, document, [f"{stem}.d.png"])
    text = (tmp_path / HTML_NAME).read_text(encoding="utf-8")
    assert "<script" not in text
    assert escape('<script>alert("x")</script>') in text
    assert page.tags <= PAGE_TAGS
    assert not any(name.startswith("on") for name in page.attributes)
    assert page.sources(key) == [quote(f"{stem}.d.png", safe="")]


def test_no_pareto_section_without_a_sweep(tmp_path):
    _write(tmp_path, _document({"shadow_map:sun": _result({"mae": 0.1})}), ["shadow_map.png"])
    assert "Accuracy vs time" not in (tmp_path / HTML_NAME).read_text(encoding="utf-8")


def test_pareto_charts_svgs_and_csv_are_shown_where_a_sweep_wrote_them(tmp_path):
    (tmp_path / "pareto.csv").write_text("result,size,error,wall_ms\n")
    (tmp_path / "pareto_mae.svg").write_text("<svg/>")
    page = _write(tmp_path, _document({"shadow_map:sun": _result({"mae": 0.1})}), ["pareto_mae.png", "pareto_edge_aliasing.png"])
    text = (tmp_path / HTML_NAME).read_text(encoding="utf-8")
    assert "Accuracy vs time" in text and 'href="pareto.csv"' in text and 'href="pareto_mae.svg"' in text
    assert [image["src"] for image in page.images[None]] == ["pareto_edge_aliasing.png", "pareto_mae.png"]


@pytest.fixture(scope="module")
def report(gl_ctx, tmp_path_factory):
    """A real report of sphere-over-plane at 96x72: (folder, files written)."""
    from hybrid.pipeline.analysis import analyze, select_techniques
    from hybrid.scene.builtin import builtin_scene
    from hybrid.report.write import write_report

    scene = replace(builtin_scene("sphere-over-plane").with_resolution(96, 72), techniques=("shadow_map",))
    analysis = analyze(scene, select_techniques(scene, {"shadow_map": {"size": 256}}), repeats=0)
    out = tmp_path_factory.mktemp("report")
    return out, write_report(analysis, out, source="sphere-over-plane", options={})


@pytest.mark.gl
def test_write_report_writes_an_index_showing_every_preview(report):
    out, written = report
    assert out / HTML_NAME in written
    page = _Page((out / HTML_NAME).read_text(encoding="utf-8"))
    shown = {image["src"] for images in page.images.values() for image in images}
    assert shown == {path.name for path in out.glob("*.png")}
    crops = [path.name for path in out.glob("shadow_map-sun.crops.png")]  # written where a receiver is misclassified
    assert page.sources("shadow_map:sun") == [
        "shadow_map.png", "truth.png", "shadow_map-sun.error_class.png", *crops, "shadow_map-sun.d.png"
    ]


@pytest.mark.gl
@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (Debian: apt-get install chromium; .ci/run does)")
def test_the_page_renders_in_headless_chromium_with_every_image_and_no_console_error(report, tmp_path):
    from playwright.sync_api import sync_playwright

    out, _ = report
    problems, requests = [], []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=60_000)
        try:
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            page.on("console", lambda message: message.type == "error" and problems.append(message.text))
            page.on("pageerror", lambda error: problems.append(str(error)))
            page.on("requestfailed", lambda request: problems.append(f"failed: {request.url}"))
            page.on("request", lambda request: requests.append(request.url))
            page.goto((out / HTML_NAME).as_uri(), wait_until="load")
            heading = page.inner_text("h1")
            images = page.eval_on_selector_all(
                "img", "all => all.map(i => [i.getAttribute('src'), i.complete && i.naturalWidth > 0])"
            )
            height = page.evaluate("document.body.scrollHeight")
        finally:
            browser.close()
    assert "sphere-over-plane" in heading
    assert height > 500
    assert {src for src, _ in images} == {path.name for path in out.glob("*.png")}
    assert [src for src, loaded in images if not loaded] == []
    assert problems == []
    assert all(url.startswith("file://") for url in requests), requests


SCREENSHOTS = "HYBRID_SCREENSHOTS"  # set to a folder (docs/) to keep the screenshots the README shows


@pytest.fixture(scope="module")
def demo_like_report(tmp_path_factory, gl_ctx):
    """long-field with three shadow maps, as `make demo` analyses it, at 640x360: (folder, document)."""
    from hybrid.pipeline.analysis import analyze, select_techniques
    from hybrid.report.write import write_report
    from hybrid.scene.builtin import builtin_scene

    scene = replace(builtin_scene("long-field").with_resolution(640, 360), techniques=("shadow_map", "pssm", "lispsm"))
    analysis = analyze(scene, select_techniques(scene), repeats=0)
    out = tmp_path_factory.mktemp("demo-like")
    write_report(analysis, out, source="long-field", options={})
    return out, analysis.document


@pytest.mark.gl
@pytest.mark.slow
@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (Debian: apt-get install chromium; .ci/run does)")
@pytest.mark.parametrize("width", [1024, 1600])
def test_the_page_never_scrolls_sideways_and_opens_on_every_techniques_error_map(demo_like_report, width, tmp_path):
    import os

    from PIL import Image
    from playwright.sync_api import sync_playwright

    out, document = demo_like_report
    folder = os.environ.get(SCREENSHOTS)
    shot, first_screen = tmp_path / "page.png", (Path(folder) if folder else tmp_path) / f"report-{width}.png"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=60_000)
        try:
            page = browser.new_page(viewport={"width": width, "height": 900})
            page.goto((out / HTML_NAME).as_uri(), wait_until="load")
            page.screenshot(path=str(shot), full_page=True)
            page.screenshot(path=str(first_screen))  # what a reader sees on opening it (the README shows these)
            scroll_width = page.evaluate("document.documentElement.scrollWidth")
            glance = page.eval_on_selector_all(".glance img", "all => all.map(i => i.getBoundingClientRect().top)")
            shown = page.eval_on_selector_all(".glance .map-only", "all => all.map(d => d.getBoundingClientRect().width)")
        finally:
            browser.close()
    assert Image.open(shot).width == width  # a page wider than the window would make a wider full-page screenshot
    assert scroll_width <= width
    assert len(glance) == 3 and min(glance) < 900  # the three error maps start on the first screen
    assert all(w == document["resolution"][0] + 2 for w in shown)  # each at its own pixels, plus its border


def test_metrics_are_grouped_and_the_glossary_explains_only_what_the_page_shows(tmp_path):
    from hybrid.report.html import metric_group

    assert [metric_group(m) for m in ("misclassified", "mae_occluded", "d_median", "rays", "receivers")] == ["error", "error", "sampling error d", "cost", "where"]
    results = {"shadow_map:sun": _result({"misclassified": 0.25, "d_median": 1.5, "receivers": 10})}
    _write(tmp_path, _document(results), ["shadow_map.png"])
    text = (tmp_path / HTML_NAME).read_text(encoding="utf-8")
    assert '<th colspan="2">error</th>' in text and '<th colspan="2">sampling error d</th>' in text
    glossary = text[text.index("<h2>Glossary</h2>") :]
    assert "<code>misclassified</code>" in glossary and "<code>d_median</code>" in glossary
    assert "flicker_total" not in glossary


class _EmptyElements(HTMLParser):
    """The container elements of a page with neither text nor a child element: the page's empty cards."""

    CONTAINERS = {"main", "section", "div", "figure", "table", "tbody", "dl", "p"}
    VOID = {"meta", "link", "img"}

    def __init__(self, text):
        super().__init__()
        self.open, self.empty = [], []
        self.feed(text)

    def handle_starttag(self, tag, attrs):
        if self.open:
            self.open[-1][2] = True
        if tag not in self.VOID:
            self.open.append([tag, dict(attrs), False])

    def handle_endtag(self, tag):
        name, attrs, filled = self.open.pop()
        assert name == tag, f"<{name}> closed by </{tag}>"
        if name in self.CONTAINERS and not filled:
            self.empty.append((name, attrs))

    def handle_data(self, data):
        if self.open and data.strip():
            self.open[-1][2] = True


def test_no_card_chart_grid_or_section_is_empty_and_a_result_without_previews_shows_its_table_alone(tmp_path):
    results = {
        "shadow_map:sun": _result({"misclassified": 0.25}),
        "shadow_volume": _result({"meshes": 9}),  # the technique's mesh topology: a result with no preview
        "gbuffer": _result({"primary_agreement": 1.0}),
    }
    page = _write(tmp_path, _document(results), ["shadow_map.png"])
    text = (tmp_path / HTML_NAME).read_text(encoding="utf-8")
    assert _EmptyElements(text).empty == []
    assert re.search(r"</h2>\s*(<h2>|</main>)", text) is None  # every heading has something under it
    assert "At a glance" not in text and "Other previews" not in text and "Accuracy vs time" not in text
    assert page.sources("shadow_volume") == [] and page.sources("gbuffer") == []
    for key in ("shadow_volume", "gbuffer"):
        card = text[text.index(f"<h3>{key}</h3>") :].split("</section>")[0]
        assert "<table>" in card and "result-body" not in card and "figures" not in card


def test_new_preview_kinds_take_their_place_and_caption_in_a_result(tmp_path):
    from hybrid.report.html import KIND_CAPTIONS

    stem = "pssm-sun"
    kinds = ["regions", "count", "split", "d", "crops", "error", "error_class", "zeta"]
    names = ["pssm.png", "truth.png", *(f"{stem}.{kind}.png" for kind in kinds)]
    page = _write(tmp_path, _document({"truth:sun": _result({}), "pssm:sun": _result({"mae": 0.1})}), names)
    assert page.sources("pssm:sun") == [
        "pssm.png", "truth.png", *(f"{stem}.{kind}.png" for kind in ["error_class", "error", "crops", "d", "split", "count", "regions", "zeta"])
    ]  # fmt: skip
    text = (tmp_path / HTML_NAME).read_text(encoding="utf-8")
    for kind in ("error", "crops", "split", "count", "regions"):
        assert f"<figcaption>{escape(KIND_CAPTIONS[kind])}</figcaption>" in text
    assert KIND_CAPTIONS["error"] == "signed error, technique − truth"
    assert "<figcaption>zeta</figcaption>" in text  # a kind without a caption is named as it is


def test_an_image_is_shown_at_the_zoom_of_the_maps_beside_it(tmp_path):
    """At 160x120 the maps are drawn twice as large; the image and the truth are shown so, pixel on pixel."""
    from PIL import Image

    from hybrid.report.previews import save_heatmap_png

    width, height = 160, 120
    error_map = tmp_path / "ssao.error.png"
    save_heatmap_png(error_map, np.zeros((height, width)), np.ones((height, width), bool), label="AO error", log=False, center=0.0)
    for name in ("ssao.png", "truth.ao.png"):
        save_image_png(tmp_path / name, np.zeros((height, width, 3)))
    document = _document({"truth.ao": _result({}), "ssao": _result({"mae": 0.1}, {"truth": "truth.ao"})}) | {"resolution": [width, height]}
    page = _Page(write_html_report(tmp_path, document, sorted(tmp_path.glob("*.png"))).read_text(encoding="utf-8"))
    with Image.open(error_map) as png:
        map_width, map_height, png_size = width * int(png.text["Zoom"]), height * int(png.text["Zoom"]), png.size
    shown = {image["src"]: image for image in page.images["ssao"]}
    assert map_width == 2 * width
    for name in ("ssao.png", "truth.ao.png"):
        assert (int(shown[name]["width"]), int(shown[name]["height"])) == (map_width, map_height)
    assert (int(shown["ssao.error.png"]["width"]), int(shown["ssao.error.png"]["height"])) == png_size  # a map at its own size


def test_a_note_names_each_scene_light_a_technique_does_not_shadow(tmp_path):
    results = {
        "shadow_map:sun": _result({"misclassified": 0.1}),
        "shadow_map:lamp": _result({"misclassified": 0.1}),
        "pssm:sun": _result({"misclassified": 0.1}) | {"light_kinds": ["directional"]},  # as metrics.json records it
        "ssao": _result({"mae": 0.1}),  # AO shadows no light: no note
    }
    lights = [{"name": "sun", "kind": "directional"}, {"name": "lamp", "kind": "spot"}]
    _write(tmp_path, _document(results) | {"lights": lights}, [])
    summary = (tmp_path / HTML_NAME).read_text(encoding="utf-8").split("<h2>Techniques</h2>")[0]
    notes = re.findall(r'<p class="note">([^<]*)</p>', summary)[1:]  # after the header's note on times
    assert notes == [str(escape("pssm does not shadow the spot light 'lamp': it supports directional lights"))]
    _write(tmp_path, _document(results), [])  # a report from before metrics.json listed its lights
    assert "does not shadow" not in (tmp_path / HTML_NAME).read_text(encoding="utf-8")


def test_an_ao_result_shows_the_truth_of_its_definition_though_that_truth_reports_to_truth_ao(tmp_path):
    results = {"truth.ao": _result({"rays": 99}), "ssao": _result({"mae": 0.1}, {"truth": "truth.ao.cosine"})}
    page = _write(tmp_path, _document(results), ["ssao.png", "truth.ao.png", "truth.ao.cosine.png"])
    assert page.sources("ssao") == ["ssao.png", "truth.ao.cosine.png"]


def test_a_results_table_shows_its_wall_times_spread_over_the_repeats(tmp_path):
    result = _result({"misclassified": 0.01}) | {"time_ms": {"wall": 1.5, "wall_min": 1.25, "wall_max": 2.5, "repeats": 3, "source": "wall"}}
    page = render_page(tmp_path, _document({"shadow_map:sun": result}), [])
    assert "wall time, fastest to slowest repeat" in page and "1.25 ms to 2.5 ms" in page


WIDTHS = (1024, 1400, 1920)  # a laptop, a desktop window, a full HD screen


@pytest.fixture(scope="module")
def wide_report(tmp_path_factory):
    """A report folder like the demo's, from drawn PNGs (no GL): 512x384 maps with legends, charts and a preview wider than a narrow page."""
    from PIL import Image

    from hybrid.report.penumbra_plot import PENUMBRA_PNG
    from hybrid.report.previews import save_class_map_png, save_heatmap_png

    out = tmp_path_factory.mktemp("wide")
    width, height = 512, 384
    ramp = np.linspace(0.0, 1.0, width)[None, :].repeat(height, axis=0)
    classes = (ramp * 3).astype(int) % 3
    labels = {0: ("correct: lit", "#d8d8d8"), 1: ("correct: shadow", "#808080"), 2: ("false shadow, edge aliasing", "#f4a0a0")}
    for name in ("shadow_map.png", "pssm.png", "truth.png", "ssao.png", "truth.ao.cosine.png"):
        save_image_png(out / name, np.dstack([ramp] * 3))
    for stem in ("shadow_map-sun", "pssm-sun"):
        save_class_map_png(out / f"{stem}.error_class.png", classes, labels)
        save_heatmap_png(out / f"{stem}.d.png", ramp + 0.01, np.ones_like(ramp, bool), label="d: shadow-map texel size in screen pixels")
    save_heatmap_png(out / "ssao.error.png", ramp - 0.5, np.ones_like(ramp, bool), label="AO error", log=False, center=0.0)
    wide = (("pareto_misclassified.png", (1100, 500)), ("pareto_edge_aliasing.png", (770, 495)), (PENUMBRA_PNG, (660, 440)),
            ("shadow_map-sun.crops.png", (1100, 240)))  # fmt: skip
    for name, size in wide:
        Image.new("RGB", size, "white").save(out / name)  # the charts' sizes, a chart and a preview wider than a 1024 px page's card
    long_options = {"definitions": [{"weighting": "uniform", "falloff": "quadratic", "radius": 1.0}] * 4}  # one unbreakable-looking option
    results = {
        "truth:sun": _result({"rays": 24}),
        "shadow_map:sun": _result({"misclassified": 0.25, "d_median": 1.5, "excluded_primary_disagreement": 3}, {"size": 256}),
        "pssm:sun": _result({"misclassified": 0.125, "d_median": 0.5, **{f"misclassified_metric_{i}": 0.1 for i in range(30)}}),
        "truth.ao.cosine": _result({"rays": 99}, long_options),
        "ssao": _result({"mae": 0.1}, {"truth": "truth.ao.cosine"}),
    }
    document = _document(results, scene="wide") | {"resolution": [width, height]}
    write_html_report(out, document, sorted(out.glob("*.png")))
    return out


# Per page: its scroll and client widths, each figure or image not inside its card's content box (an image of the
# glance shows through its clip), each figure whose content overflows it (cut in a scroll box), and each result's
# figures as [src, top, shown width, own width, room] (room: the width its row of figures has).
_LAYOUT = """() => {
  const inner = e => { const r = e.getBoundingClientRect(), s = getComputedStyle(e);
    return {left: r.left + parseFloat(s.borderLeftWidth) + parseFloat(s.paddingLeft),
            right: r.right - parseFloat(s.borderRightWidth) - parseFloat(s.paddingRight)}; };
  const src = e => (e.querySelector('img') || e).getAttribute('src');
  const outside = [], clipped = [], cards = {};
  for (const e of document.querySelectorAll('figure, figure img')) {
    const box = (e.closest('.map-only') || e).getBoundingClientRect(), card = inner(e.closest('section.result, main'));
    if (box.left < card.left - 0.5 || box.right > card.right + 0.5) outside.push([e.tagName, src(e)]);
    if (e.tagName === 'FIGURE' && (e.scrollWidth > e.clientWidth || e.scrollHeight > e.clientHeight)) clipped.push(src(e));
  }
  for (const card of document.querySelectorAll('section.result')) {
    cards[card.querySelector('h3').textContent] = [...card.querySelectorAll('figure img')].map(i => {
      const row = i.closest('.figures'); const box = i.getBoundingClientRect();
      return [i.getAttribute('src'), Math.round(box.top), box.width, +i.getAttribute('width') + 2, row.clientWidth]; });
  }
  const root = document.documentElement;
  return {scroll: [root.scrollWidth, root.clientWidth], outside, clipped, cards};
}"""


@pytest.mark.skipif(CHROMIUM is None, reason="no chromium binary (Debian: apt-get install chromium; .ci/run does)")
def test_the_page_fits_1024_1400_and_1920_px_with_no_chart_cut_and_maps_side_by_side_where_they_fit(wide_report):
    from playwright.sync_api import sync_playwright

    layouts = {}
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, timeout=60_000)
        try:
            page = browser.new_page(viewport={"width": WIDTHS[0], "height": 900})
            page.goto((wide_report / HTML_NAME).as_uri(), wait_until="load")
            for width in WIDTHS:
                page.set_viewport_size({"width": width, "height": 900})
                layouts[width] = page.evaluate(_LAYOUT)
        finally:
            browser.close()
    for width, layout in layouts.items():
        scroll, client = layout["scroll"]
        assert client == width and scroll <= client, (width, layout["scroll"])  # no sideways scroll
        assert layout["outside"] == [], width  # every figure and image inside its card
        assert layout["clipped"] == [], width  # no chart or map cut in a scroll box
        for key, images in layout["cards"].items():
            for src, _, shown, own, room in images:  # at its own pixels where it fits, else exactly as wide as its row
                assert shown == pytest.approx(min(own, room), abs=0.5), (width, key, src, shown, own, room)
    tops = {width: {src: top for src, top, *_ in layout["cards"]["ssao"]} for width, layout in layouts.items()}
    assert tops[1920]["ssao.png"] == tops[1920]["truth.ao.cosine.png"] == tops[1920]["ssao.error.png"]  # image, truth, error in a row
    assert tops[1400]["ssao.png"] == tops[1400]["truth.ao.cosine.png"] < tops[1400]["ssao.error.png"]  # the error map wraps below
    assert tops[1024]["ssao.png"] < tops[1024]["truth.ao.cosine.png"]  # 1024: one 514 px panel a row
    shrunk = {src for src, _, shown, own, _ in layouts[1024]["cards"]["shadow_map:sun"] if shown < own}
    assert shrunk == {"shadow_map-sun.crops.png"}  # the one preview wider than a 1024 px card


def test_the_summary_ranks_each_effect_by_its_headline_with_the_sentence_and_lists_costs_apart(tmp_path):
    """The page's first table: soft shadows ranked by the penumbra's RMSE (the worst has the lowest overall MAE), truths and the G-buffer as costs."""

    def soft(rmse, mae, wall):
        entry = _result({"rmse_penumbra": rmse, "rmse_penumbra_interval": [rmse - 0.001, rmse + 0.001], "mae": mae})
        return entry | {"role": "technique", "effect": "soft_shadows", "time_ms": {"wall": wall, "gpu": None}}

    results = {
        "pcf_soft:disk": soft(0.22, 0.007, 20.0),
        "pcss:disk": soft(0.08, 0.003, 23.0),
        "rt_soft:disk": soft(0.05, 0.002, 95.0),
        "gbuffer": _result({}) | {"role": "scene", "effect": "scene"},
        "truth:disk": _result({"rays": 1}) | {"role": "truth", "effect": "soft_shadows", "time_ms": {"wall": 6583.7, "gpu": None}},
    }
    _write(tmp_path, _document(results), [])
    summary = (tmp_path / HTML_NAME).read_text(encoding="utf-8").split("<h2>Techniques</h2>")[0]
    assert "soft shadows: ranked by rmse_penumbra" in summary
    ranked = re.findall(r'<tr><td class="num">(\d*)</td><td><a href="#[^"]+">([^<]+)</a></td><td class="num">([^<]+)</td>', summary)
    assert ranked == [("1", "rt_soft:disk", "0.0500"), ("2", "pcss:disk", "0.0800"), ("3", "pcf_soft:disk", "0.2200")]
    assert '<p class="verdict">Best: rt_soft:disk (rmse_penumbra 0.0500, 95% interval [0.0490, 0.0510]); cheapest within 2x of its error: pcss:disk' in summary
    assert "<td>truth:disk</td><td>ray-traced truth</td><td class=\"num\">6,584 ms</td>" in summary


def test_the_settings_the_run_chose_are_listed_as_defaults_and_derived_and_no_section_without_any(tmp_path):
    notes = ["no light: a sun 45 degrees up <from the right>"]
    derived = ["volume.r16.grid: cell size 0.125: the scene box's longest side (2) over the grid option's 16 cells"]
    page = render_page(tmp_path, _document({"shadow_map:sun": _result({"mae": 0.1})}) | {"notes": notes, "derived": derived}, [])
    section = page.split("<h2>Settings the run chose</h2>")[1].split("<h2>")[0]
    assert re.findall(r"<dt>(\w+)</dt><dd>([^<]*)</dd>", section) == [("default", str(escape(notes[0]))), ("derived", str(escape(derived[0])))]
    assert "Settings the run chose" not in render_page(tmp_path, _document({"shadow_map:sun": _result({"mae": 0.1})}), [])


def test_a_maps_legend_is_written_beneath_it_from_its_pngs_text(tmp_path):
    """The key of each map (classes with colour, share and count; a colour bar's scale and ticks; the crops' captions) is the page's text, not pixels."""
    from hybrid.report.crops import save_crops_png
    from hybrid.report.previews import save_class_map_png, save_heatmap_png

    classes = np.zeros((12, 20), int)
    classes[:3] = 1
    labels = {0: ("correct: lit", "#d9d9d9"), 1: ("false shadow, edge aliasing", "#ff9896")}
    rgb = save_class_map_png(tmp_path / "shadow_map-sun.error_class.png", classes, labels)
    save_heatmap_png(tmp_path / "shadow_map-sun.d.png", np.geomspace(0.1, 10.0, 240).reshape(12, 20), np.ones((12, 20), bool), label="d: texels", center=1.0)
    save_crops_png(tmp_path / "shadow_map-sun.crops.png", rgb, (classes == 1).astype(float), weighted=False)
    save_image_png(tmp_path / "shadow_map.png", np.zeros((12, 20, 3)))
    document = _document({"shadow_map:sun": _result({"misclassified": 0.25})}) | {"resolution": [20, 12]}
    text = write_html_report(tmp_path, document, sorted(tmp_path.glob("*.png"))).read_text(encoding="utf-8")
    card = text[text.index("<h3>shadow_map:sun</h3>") :].split("</section>")[0]
    figures = dict(re.findall(r'<figure><a href="([^"]+)">(.*?)</figure>', card, flags=re.S))
    classes_figure = figures["shadow_map-sun.error_class.png"]
    assert "share of 240 receivers" in classes_figure
    assert '<td class="swatch" style="background:#ff9896"></td><td>false shadow, edge aliasing: 25.00 %, 60 px</td>' in classes_figure
    bar = figures["shadow_map-sun.d.png"]
    assert "d: texels" in bar and "log scale, 0.1 to 10" in bar and "linear-gradient(to right, #053061 0%" in bar
    assert [tick for tick in re.findall(r'<div style="left:[^"]+">([^<]+)</div>', bar)] == ["0.1", "1", "10"]
    assert "x 0–19, y 0–2: 60 px (×9)" in figures["shadow_map-sun.crops.png"]
    assert "legend" not in figures["shadow_map.png"]  # an image has no key
    assert _EmptyElements(text).empty == []
    assert _Page(text).tags <= PAGE_TAGS
