"""reports/index.html (bench/report_page.py): built from the folder's Markdown and PNGs, checked
in headless Chromium: every table there with the Markdown's rows and cells, every image
decoded, a click on a header sorts, nothing fetched from a network; a screenshot is saved in the
test's tmp folder."""

import re
import shutil
from pathlib import Path

import pytest

from pathlife.bench.report_page import EMBED_BUDGET_BYTES, report_page_html, write_report_page
from pathlife.cli.entry import main

REPORTS = Path(__file__).parents[1] / "reports"
CHROMIUM_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
                  "--disable-component-update", "--disable-sync", "--no-first-run")
SMOOTHNESS_MD = """# Smoothness

### planar2-swing: a made-up table for the page test

| solver | max jerk ratio | note |
|---|---|---|
| convex | 12.5 | — |
| dp | 3.25 | — |
| sqp-sparse | 1,250.0 | text |
"""


def markdown_tables(folder: Path) -> list[list[list[str]]]:
    """Every pipe table of the page's Markdown sources, in page order: its body rows' cells (as
    text: code spans without their backticks)."""
    tables, rows = [], None
    for name in ("README.md", "table2.md", "table3.md", "knot_only.md", "smoothness.md"):
        if not (folder / name).exists():
            continue
        for line in (folder / name).read_text().splitlines() + [""]:
            if line.startswith("|"):
                cells = [c.strip().replace("`", "") for c in line.strip().strip("|").split("|")]
                if rows is None:
                    rows = []                    # the header row
                elif not all(re.fullmatch(r":?-+:?", c) for c in cells):
                    rows.append(cells)
            elif rows is not None:
                tables.append(rows)
                rows = None
    return tables


def sort_key(text: str):
    """The page's order (its cellValue): numbers by value first, then text."""
    number = re.match(r"[+-]?(\d+\.?\d*|\.\d+)(e[+-]?\d+)?", text.replace(",", ""), re.I)
    if text == "inf":
        return (0, float("inf"), "")
    return (0, float(number.group(0)), "") if number else (1, 0.0, text)


@pytest.fixture(scope="module")
def committed_folder(tmp_path_factory) -> Path:
    """The repository's bench reports (Markdown and PNGs) and a smoothness table: a page with every
    kind of table and figure, without running a bench."""
    folder = tmp_path_factory.mktemp("reports")
    for path in list(REPORTS.glob("*.md")) + list(REPORTS.glob("*.png")):
        shutil.copy(path, folder)
    (folder / "smoothness.md").write_text(SMOOTHNESS_MD)
    write_report_page(folder, ("m16ib-xz", "planar2-swing"))
    return folder


@pytest.fixture(scope="module")
def browser(tmp_path_factory):
    """Headless Chromium driven by selenium and the system's chromedriver (no download)."""
    webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (pip install selenium)")
    from selenium.webdriver.chrome.service import Service
    binary = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)
    driver_path = shutil.which("chromedriver")
    if binary is None or driver_path is None:
        pytest.skip("no Chromium and chromedriver on PATH (Debian: apt-get install chromium chromium-driver)")
    options = webdriver.ChromeOptions()
    options.binary_location = binary
    for flag in CHROMIUM_FLAGS + (f"--user-data-dir={tmp_path_factory.mktemp('chromium-profile')}",
                                  "--window-size=1400,1000"):
        options.add_argument(flag)
    driver = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    yield driver
    driver.quit()


def check_in_browser(driver, folder: Path, screenshot: Path) -> None:
    from selenium.webdriver.common.by import By
    driver.get((folder / "index.html").as_uri())
    expected = markdown_tables(folder)
    tables = driver.find_elements(By.TAG_NAME, "table")
    assert len(tables) == len(expected) > 0
    for table, rows in zip(tables, expected, strict=True):
        shown = [[td.get_attribute("textContent").strip() for td in tr.find_elements(By.TAG_NAME, "td")]
                 for tr in table.find_elements(By.CSS_SELECTOR, "tbody tr")]
        assert shown == rows
    images = driver.find_elements(By.TAG_NAME, "img")
    assert len(images) == len(list(folder.glob("*.png"))) > 0
    for image in images:
        assert driver.execute_script("return arguments[0].complete && arguments[0].naturalWidth", image) > 0, \
            image.get_attribute("alt")
    fetched = driver.execute_script("return performance.getEntriesByType('resource').map(e => e.name)")
    assert all(not name.startswith(("http:", "https:")) for name in fetched), fetched
    # a click on a header sorts: the table with the most numbers in its last column, twice
    most = max(range(len(expected)), key=lambda i: sum(sort_key(row[-1])[0] == 0 for row in expected[i]))
    table = tables[most]
    header = table.find_elements(By.CSS_SELECTOR, "thead th")[-1]
    column = len(expected[most][0])
    for direction in ("ascending", "descending"):
        header.click()
        assert header.get_attribute("aria-sort") == direction
        cells = [td.get_attribute("textContent").strip()
                 for td in table.find_elements(By.CSS_SELECTOR, f"tbody tr td:nth-child({column})")]
        numbers = [c for c in cells if sort_key(c)[0] == 0]
        assert sorted(numbers, key=sort_key, reverse=direction == "descending") == numbers
        assert cells[:len(numbers)] == numbers and len(numbers) >= 2      # numbers first, then text
    height = driver.execute_script("return document.documentElement.scrollHeight + window.outerHeight"
                                   " - window.innerHeight")      # the whole page in the window
    driver.set_window_size(1400, min(height, 16000))
    driver.execute_script("window.scrollTo(0, 0)")
    assert driver.save_screenshot(str(screenshot))


def test_the_page_renders_in_chromium(committed_folder, browser, tmp_path):
    check_in_browser(browser, committed_folder, tmp_path / "report_page.png")
    print(f"screenshot: {tmp_path / 'report_page.png'}")


def test_the_page_is_self_contained_and_small(committed_folder):
    page = (committed_folder / "index.html").read_text()
    assert len(page.encode()) < EMBED_BUDGET_BYTES
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", page)
    assert page.count('src="data:image/png;base64,') == len(list(committed_folder.glob("*.png")))


def test_the_smoothness_table_is_shown_only_where_it_exists(committed_folder, tmp_path):
    assert "a made-up table for the page test" in (committed_folder / "index.html").read_text()
    folder = tmp_path / "reports"
    shutil.copytree(committed_folder, folder)
    (folder / "smoothness.md").unlink()
    assert "Smoothness" not in report_page_html(folder, ("m16ib-xz", "planar2-swing"))


def test_past_the_budget_figures_are_linked_from_the_folder(committed_folder):
    page = report_page_html(committed_folder, ("m16ib-xz", "planar2-swing"), embed_budget_bytes=0)
    assert "base64" not in page
    linked = re.findall(r'<img src="([^"]+)"', page)
    assert sorted(linked) == sorted(p.name for p in committed_folder.glob("*.png"))


@pytest.mark.slow
def test_a_quick_bench_writes_a_page_that_renders(tmp_path, browser, capsys):
    """`pathlife bench --quick` (one problem, one back-end, two sizes) writes index.html."""
    out = tmp_path / "reports"
    assert main(["bench", "--quick", "--problems", "planar2-swing", "--solvers", "convex", "--sizes", "10", "20",
                 "--repeats", "1", "--out", str(out)]) == 0
    check_in_browser(browser, out, tmp_path / "report_page.png")
