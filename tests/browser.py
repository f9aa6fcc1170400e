"""Headless Chromium for the explorer's tests: Debian's ``chromium`` (installed by ``scripts/test``)
driven by Playwright. Never skipped: a missing browser fails the tests that need it."""

from __future__ import annotations

import os
import shutil
from contextlib import contextmanager
from dataclasses import dataclass, field

# the flags of a closed network: no background connections, no first-run or update checks
CHROMIUM_ARGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync")


def chromium_path() -> str:
    path = os.environ.get("REDBENCH_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")
    assert path, "no chromium on PATH: scripts/test installs Debian's chromium (apt-get install chromium)"
    return path


@dataclass
class Messages:
    """What a page said: console messages by type, and uncaught exceptions."""

    console: list[tuple[str, str]] = field(default_factory=list)
    exceptions: list[str] = field(default_factory=list)

    def errors(self) -> list[str]:
        return [text for kind, text in self.console if kind == "error"] + self.exceptions

    def warnings(self) -> list[str]:
        """The page's warnings (Vega's among them); not the software GL driver's own performance notes
        ("[.WebGL-…] GL Driver Message …"), which headless Chromium's SwiftShader prints about itself."""
        return [text for kind, text in self.console if kind == "warning" and not text.startswith("[.WebGL-")]


@contextmanager
def browser():
    from playwright.sync_api import sync_playwright

    with sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=chromium_path(), args=list(CHROMIUM_ARGS))
        try:
            yield chromium
        finally:
            chromium.close()


def open_page(chromium, url: str):
    """A new page at ``url``, waited for until the explorer has drawn its view; and its messages."""
    page = chromium.new_page(viewport={"width": 1400, "height": 1000})
    messages = Messages()
    page.on("console", lambda m: messages.console.append((m.type, m.text)))
    page.on("pageerror", lambda e: messages.exceptions.append(str(e)))
    page.goto(url)
    wait_ready(page)
    return page, messages


def wait_ready(page, route: str | None = None) -> None:
    """Wait until the explorer has drawn a view (``route``: that one, e.g. ``cell/3``, ``compare``)."""
    page.wait_for_function("([route]) => window.explorer !== undefined && window.explorer.ready === true && "
                           "(route === null || window.explorer.route === route)", arg=[route], timeout=30000)
