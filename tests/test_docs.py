"""The reference pages under docs/ stay true: every command and option the command line accepts is in
docs/commands.md, in its command's row; every metric column a cell stores is in docs/metrics.md; every key of
a scene file, of its [robot] table and of a matrix file is in docs/files.md; and every link from the README to
docs/ names a page that exists."""

import argparse
import re
from pathlib import Path

import pytest

from redbench.cli import build_parser
from redbench.running.metrics import METRIC_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _rows(page: str) -> list[str]:
    return [line for line in (DOCS / page).read_text().splitlines() if line.startswith("| `redbench ")]


@pytest.mark.parametrize("command", sorted(_subcommands()))
def test_every_command_and_option_is_in_the_commands_page(command):
    rows = [row for row in _rows("commands.md") if row.startswith(f"| `redbench {command}")]
    assert rows, f"docs/commands.md has no row for `redbench {command}`"
    options = {opt for a in _subcommands()[command]._actions for opt in a.option_strings
               if opt.startswith("--") and opt != "--help"}
    text = " ".join(rows)
    missing = sorted(o for o in options if o not in text)
    assert not missing, f"`redbench {command}`: options missing from docs/commands.md: {missing}"


def test_every_metric_column_is_in_the_metrics_page():
    text = (DOCS / "metrics.md").read_text()
    stems = {m.removesuffix("_prismatic") for m in METRIC_COLUMNS}
    missing = sorted(m for m in stems if f"`{m}`" not in text)
    assert not missing, f"metrics missing from docs/metrics.md: {missing}"


def test_every_file_key_is_in_the_files_page():
    from redbench.problem.robot_table import ROBOT_KEYS
    from redbench.problem.scene import _TOP_KEYS
    from redbench.running.matrix import _TOP

    text = (DOCS / "files.md").read_text()
    for what, keys in (("scene", _TOP_KEYS), ("[robot]", ROBOT_KEYS), ("matrix", _TOP)):
        missing = sorted(k for k in keys if f"`{k}`" not in text)
        assert not missing, f"{what} keys missing from docs/files.md: {missing}"


def test_the_readmes_links_to_docs_name_pages_that_exist():
    readme = (ROOT / "README.md").read_text()
    linked = set(re.findall(r"\]\((docs/[^)#]+)", readme))
    assert linked, "the README links to no reference page"
    assert all((ROOT / page).is_file() for page in linked), linked
