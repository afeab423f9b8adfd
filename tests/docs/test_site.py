"""The documentation site: it builds with zero warnings, and a real browser renders it.

The module builds the site once, as the README's docs command does (``python -m sphinx -W
--keep-going -b html docs …``, into a temporary folder), then opens pages in headless Chromium
through selenium: Debian's ``chromium`` and ``chromium-driver`` (``.ci/run`` installs them),
named by path so that selenium-manager downloads nothing. Under ``CI=true`` a missing browser
fails the test instead of skipping it.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from urllib.parse import unquote, urlsplit

import pytest
from ci_skips import in_ci

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
INSTALL = "apt-get install chromium chromium-driver"

# The sections of every env page: the docstring's, then the generated ones.
ENV_SECTIONS = [
    "Make it",
    "Description",
    "Action space",
    "Observation space",
    "Rewards",
    "Starting state",
    "Episode end",
    "Arguments",
    "Info",
    "Version history",
    "Registration",
]

pytestmark = pytest.mark.slow  # the build alone is ~25 s


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The built site's folder; the build had exit status 0 and printed no warning."""
    out = tmp_path_factory.mktemp("docs")
    html = out / "html"
    command = [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-b", "html"]
    command += ["-d", str(out / "doctrees"), str(DOCS), str(html)]
    env = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy"}
    proc = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    log = proc.stdout + proc.stderr
    warnings = [line for line in log.splitlines() if "WARNING" in line or "ERROR" in line]
    assert proc.returncode == 0 and not warnings, "\n".join(warnings) or log[-4000:]
    return html


@pytest.fixture(scope="module")
def browser():
    missing = [str(path) for path in (CHROMIUM, CHROMEDRIVER) if not path.is_file()]
    if missing:
        why = f"{' and '.join(missing)} missing: {INSTALL}"
        if in_ci():
            pytest.fail(f"the docs test needs a browser under CI ({why})")
        pytest.skip(why)
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--window-size=1280,1600"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(str(CHROMEDRIVER)))
    driver.set_page_load_timeout(60)
    try:
        yield driver
    finally:
        driver.quit()


def _open(driver, page: Path) -> None:
    assert page.is_file(), page
    driver.get(page.as_uri())


def _headings(driver, tag: str) -> list[str]:
    from selenium.webdriver.common.by import By

    article = driver.find_element(By.CSS_SELECTOR, "article[role=main]")
    # furo appends a "¶" link to each heading; the text is the heading's own
    return [h.text.replace("¶", "").strip() for h in article.find_elements(By.TAG_NAME, tag)]


def _remote_resources(driver) -> list[str]:
    """What the page loads from the network (scripts, stylesheets, images, frames): nothing,
    so the site reads offline (no CDN MathJax, no web fonts)."""
    return driver.execute_script(
        "return Array.from(document.querySelectorAll("
        "'script[src], link[rel=stylesheet], img, iframe'))"
        ".map(e => e.src || e.href).filter(u => !u.startsWith('file:'));"
    )


def _broken_images(driver) -> list[str]:
    """The page's images that did not render: each scrolled to (none is left lazy), then
    waited for until it is complete."""
    from selenium.webdriver.common.by import By
    from selenium.webdriver.support.ui import WebDriverWait

    images = driver.find_elements(By.TAG_NAME, "img")
    assert images, f"{driver.current_url} shows no image"
    for image in images:
        driver.execute_script("arguments[0].scrollIntoView();", image)
    WebDriverWait(driver, 30).until(
        lambda d: d.execute_script("return Array.from(document.images).every(img => img.complete);")
    )
    return driver.execute_script(
        "return Array.from(document.images)"
        ".filter(img => !(img.complete && img.naturalWidth > 0)).map(img => img.src);"
    )


def test_every_env_id_and_command_has_its_page(site):
    from agents.cli import SUBCOMMANDS
    from simplecar_env.tasks import ALL_TASKS

    for env_id in ALL_TASKS:
        assert (site / "envs" / f"{env_id}.html").is_file(), env_id
    index = (site / "envs" / "index.html").read_text(encoding="utf-8")
    assert all(f'href="{env_id}.html"' in index for env_id in ALL_TASKS)
    cli = (site / "cli.html").read_text(encoding="utf-8")
    assert 'id="simplecar"' in cli
    for name, (module, _, _) in SUBCOMMANDS.items():
        __import__(module)  # every subcommand's module imports, so each has its section
        assert f'id="simplecar-{name}"' in cli, name


def test_api_reference_documents_the_modules(site):
    api = (site / "api.html").read_text(encoding="utf-8")
    for module in ("simplecar_env.dynamics", "simplecar_env.tasks", "agents.policies.law"):
        assert f'id="module-{module}"' in api, module
    assert 'id="simplecar_env.tasks.register_task"' in api


def test_index_renders(site, browser):
    from selenium.webdriver.common.by import By

    _open(browser, site / "index.html")
    assert browser.title.startswith("SimpleCar"), browser.title
    assert _headings(browser, "h1") == ["SimpleCar"]
    captions = {c.text for c in browser.find_elements(By.CSS_SELECTOR, ".caption-text")}
    for section in (
        "Getting started",
        "Environments",
        "Guides",
        "Tutorials",
        "Results",
        "Reference",
    ):
        assert any(section.lower() == c.lower() for c in captions), (section, captions)
    assert _broken_images(browser) == []
    assert _remote_resources(browser) == []


def test_env_page_renders_and_links_resolve(site, browser):
    from selenium.webdriver.common.by import By

    page = site / "envs" / "SimpleCar-v0.html"
    _open(browser, page)
    assert browser.title.startswith("SimpleCar-v0"), browser.title
    assert _headings(browser, "h1") == ["SimpleCar-v0"]
    sections = _headings(browser, "h2")  # the docstring may have more (Model mismatch)
    assert [h for h in sections if h in ENV_SECTIONS] == ENV_SECTIONS, sections
    assert 'gym.make("SimpleCar-v0")' in browser.find_element(By.TAG_NAME, "article").text
    assert _broken_images(browser) == []
    assert _remote_resources(browser) == []

    ids = set(
        browser.execute_script("return Array.from(document.querySelectorAll('[id]'), e => e.id);")
    )
    hrefs = browser.execute_script("return Array.from(document.links, a => a.href);")
    internal = [href for href in hrefs if href.startswith("file:")]
    assert internal, "the env page links nowhere"
    for href in internal:
        parts = urlsplit(href)
        target = Path(unquote(parts.path))
        assert target.is_file(), f"{page.name} links to {href}, which does not exist"
        if target == page and parts.fragment:
            assert unquote(parts.fragment) in ids, (
                f"{page.name} links to a missing #{parts.fragment}"
            )


def test_the_model_page_reads_offline(site, browser):
    from selenium.webdriver.common.by import By

    _open(browser, site / "model.html")
    assert _headings(browser, "h1") == ["The model"]
    text = browser.find_element(By.TAG_NAME, "article").text
    assert "p = (0, 0) + 10·(cos 40°, sin 40°) = (7.66, 6.43)" in text
    assert "f = 353.55·m·k_v1" in text and "$" not in text  # no TeX left to a CDN's MathJax
    assert _broken_images(browser) == [] and _remote_resources(browser) == []
