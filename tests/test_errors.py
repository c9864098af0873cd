"""Errors a user is shown (hybrid.core.errors): the library names settings, only the CLI names its options."""

import ast
import re
from pathlib import Path

import pytest

from hybrid.cli import OPTIONS, cli_message
from hybrid.core.errors import HybridError
from hybrid.scene.source import parse_resolution

ROOT = Path(__file__).resolve().parents[1]
OPTION = re.compile(r"(?<![\w-])--[a-z][a-z-]+")


def _library_strings():
    """(file, line, text) of every string literal in hybrid outside the CLI, docstrings left out."""
    for path in (ROOT / "hybrid").rglob("*.py"):
        if "cli" in path.relative_to(ROOT / "hybrid").parts:
            continue
        tree = ast.parse(path.read_text())
        docstrings = {id(node.body[0].value) for node in ast.walk(tree) if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef)) and node.body and isinstance(node.body[0], ast.Expr)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                yield path.relative_to(ROOT), node.lineno, node.value


def test_no_message_outside_the_cli_names_a_command_line_option():
    named = [(str(path), line, OPTION.findall(text)) for path, line, text in _library_strings() if OPTION.search(text)]
    named = [entry for entry in named if entry[0] != "hybrid/techniques/catalogue.py"]  # the generated docs page tells CLI users how to set an option
    assert not named, named


def test_a_setting_the_message_begins_with_becomes_the_clis_option():
    with pytest.raises(HybridError) as caught:
        parse_resolution("640")
    assert caught.value.fields == ("resolution",) and str(caught.value).startswith("resolution 640: expected WIDTHxHEIGHT")
    assert cli_message(caught.value).startswith("--resolution 640: expected WIDTHxHEIGHT")


def test_settings_named_inside_a_message_get_their_options_added_at_its_end():
    err = HybridError("crate.toml: needs 9 GiB; choose a smaller resolution or shadow-map size", fields=("resolution", "shadow_map_size"))
    assert cli_message(err) == "crate.toml: needs 9 GiB; choose a smaller resolution or shadow-map size (--resolution, --shadow-map-size)"
    assert cli_message(HybridError("scene.toml: no camera")) == "scene.toml: no camera"


def test_every_option_the_cli_adds_is_one_of_its_own():
    from typer.main import get_command

    from hybrid.cli import app

    command = get_command(app)
    flags = {opt for sub in command.commands.values() for param in sub.params for opt in param.opts}
    assert set(OPTIONS.values()) <= flags, set(OPTIONS.values()) - flags
