"""Headless Debian Chromium driven by Playwright against pytest-django's live server."""
import os
from pathlib import Path

import pytest

from tests.studies.factories import make_stimulus_set, make_video

# Playwright's sync API keeps an event loop in this thread; the ORM calls the tests make between
# browser steps are still plain synchronous code.
os.environ.setdefault("DJANGO_ALLOW_ASYNC_UNSAFE", "true")

CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


def pytest_collection_modifyitems(items):
    for item in items:
        if "tests/e2e/" in str(item.fspath):
            item.add_marker(pytest.mark.e2e)


@pytest.fixture(scope="session")
def browser():
    if not Path(CHROMIUM).exists():
        pytest.skip(f"{CHROMIUM} is not installed")
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield browser
        browser.close()


@pytest.fixture
def page(browser):
    context = browser.new_context(viewport={"width": 1100, "height": 820})
    page = context.new_page()
    page.set_default_timeout(15000)
    yield page
    context.close()


@pytest.fixture(scope="session")
def e2e_video(tmp_path_factory):
    """A 1 s test pattern, or VPL_SCREENSHOT_VIDEO (e.g. a rendered avatar) for the docs' screenshots."""
    if os.environ.get("VPL_SCREENSHOT_VIDEO"):
        return Path(os.environ["VPL_SCREENSHOT_VIDEO"])
    return make_video(tmp_path_factory.mktemp("e2e-video") / "one.mp4", seconds=1)


@pytest.fixture
def e2e_set(transactional_db, settings, tmp_path, e2e_video):
    settings.STIMULI_ROOT = tmp_path / "stimuli"
    return make_stimulus_set("e2e", video=e2e_video, root=settings.STIMULI_ROOT, speakers=2, sentences=1)


@pytest.fixture
def shoot(tmp_path):
    """page -> name -> screenshot, into VPL_SCREENSHOT_DIR (e.g. docs/screenshots) or a temp folder."""
    folder = Path(os.environ.get("VPL_SCREENSHOT_DIR") or tmp_path)
    folder.mkdir(parents=True, exist_ok=True)

    def take(page, name):
        page.screenshot(path=str(folder / name), full_page=True)

    return take
