"""The HTML report: one self-contained page that loads in headless Chromium without a console
error, draws one polygon per quad and a mark per singular node, shows a cell's quality under
the pointer, and zooms with the wheel."""

from __future__ import annotations

import os
import re
import shutil
import tempfile

import numpy as np
import pytest

import quadblock
from canonical import PLATE_WITH_HOLE
from quadblock.report_html import html_report

#: The flags the headless browser needs on these machines: as root, no sandbox; no background
#: connections (the closed network refuses them, many at a time).
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=1200,900",
)


@pytest.fixture(scope="module")
def result():
    return quadblock.mesh(PLATE_WITH_HOLE.domain())


@pytest.fixture(scope="module")
def page(result, tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "report.html"
    quadblock.write(path, result)
    return path


def test_report_is_one_self_contained_page(page):
    text = page.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    # Nothing fetched: no script, style or image from elsewhere (the SVG namespaces are names).
    assert not re.search(r"<(link|img|iframe)\b|\ssrc=", text)
    assert not re.search(r"(href|url)\(?=?[\"']?https?:", text)


def test_report_has_a_polygon_per_quad_and_the_figures(result):
    text = html_report(result)
    assert text.count('<polygon points="') == result.mesh.n_quads
    assert text.count('class="block"') == len(result.layout.blocks)
    assert "scaled_jacobian_min" in text and "<h2>Quality</h2>" in text


def _browser():
    """A headless Chromium driven by Debian's chromedriver, or a skip when it is absent."""
    chromium, driver = shutil.which("chromium"), shutil.which("chromedriver")
    if not (chromium and driver):
        if os.environ.get("CI"):
            pytest.fail("chromium and chromedriver must be installed in CI (.ci/run does it)")
        pytest.skip("Debian's chromium and chromium-driver are not installed")
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = chromium
    for flag in CHROMIUM_FLAGS:
        options.add_argument(flag)
    options.add_argument(f"--user-data-dir={tempfile.mkdtemp(prefix='chromium-')}")
    options.set_capability("goog:loggingPrefs", {"browser": "ALL"})
    return webdriver.Chrome(options=options, service=Service(driver))


@pytest.fixture(scope="module")
def browser():
    driver = _browser()
    yield driver
    driver.quit()


def _errors(browser) -> list[str]:
    return [e["message"] for e in browser.get_log("browser") if e["level"] == "SEVERE"]


def test_console_check_sees_an_error(browser, tmp_path):
    broken = tmp_path / "broken.html"
    broken.write_text("<!DOCTYPE html><script>notDefinedAnywhere();</script>", encoding="utf-8")
    browser.get(broken.as_uri())
    assert any("notDefinedAnywhere" in message for message in _errors(browser))


def test_report_loads_in_chromium_and_draws_every_cell(browser, page, result):
    browser.get(page.as_uri())
    count = browser.execute_script("return document.querySelectorAll('#mesh polygon').length")
    assert count == result.mesh.n_quads
    quality = result.quality
    singular = int(np.count_nonzero(quality.interior & (quality.valence != 4)))
    marks = browser.execute_script("return document.querySelectorAll('#mesh .singular').length")
    assert marks == singular == 4
    assert _errors(browser) == []


def test_pointer_over_a_cell_shows_its_quality(browser, page, result):
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    browser.get(page.as_uri())
    cells = browser.find_elements(By.CSS_SELECTOR, "#mesh polygon")
    cell = cells[len(cells) // 2]
    ActionChains(browser).move_to_element(cell).perform()
    text = browser.find_element(By.ID, "info").text
    k = int(re.match(r"cell (\d+) ", text).group(1))
    assert f"scaled Jacobian {result.quality.scaled_jacobian[k]:.3f}" in text
    assert _errors(browser) == []


def test_wheel_zooms_about_the_pointer(browser, page):
    browser.get(page.as_uri())
    width = browser.execute_script(
        """const svg = document.getElementById('mesh'), r = svg.getBoundingClientRect();
        const before = svg.viewBox.baseVal.width;
        svg.dispatchEvent(new WheelEvent('wheel', {deltaY: -400, clientX: r.left + r.width / 2,
            clientY: r.top + r.height / 2, bubbles: true, cancelable: true}));
        return [before, svg.viewBox.baseVal.width];"""
    )
    assert width[1] < 0.7 * width[0]
    assert _errors(browser) == []


def test_mesh_command_writes_the_html_report(tmp_path, capsys):
    import json

    from quadblock.cli.main import main

    source = tmp_path / "plate.json"
    source.write_text(json.dumps(PLATE_WITH_HOLE.data), encoding="utf-8")
    page = tmp_path / "report.html"
    assert main(["mesh", str(source), "-o", str(tmp_path / "m.msh"), "--report", str(page)]) == 0
    assert f"wrote {page}" in capsys.readouterr().out
    assert page.read_text(encoding="utf-8").count('<polygon points="') > 100


def test_a_mesh_past_the_cell_limit_keeps_its_blocks_and_says_why(result, monkeypatch):
    monkeypatch.setattr("quadblock.report_html.MAX_CELLS", 10)
    text = html_report(result)
    assert '<polygon points="' not in text and 'id="mesh"' not in text
    assert f"{result.mesh.n_quads} cells, more than the 10" in text
    assert text.count('class="block"') == len(result.layout.blocks)
