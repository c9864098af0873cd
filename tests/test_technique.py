"""The technique registry: every option documented in --help, settable, and recorded as run."""

from dataclasses import fields
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hybrid.cli import app
from hybrid.techniques import parse_setting, registered


def test_every_technique_option_is_listed_in_analyze_help():
    result = CliRunner().invoke(app, ["analyze", "--help"], env={"COLUMNS": "200"})
    assert result.exit_code == 0
    text = " ".join(result.output.split())
    for cls in registered():
        for f in fields(cls.Options):
            assert f"{f.name} (default {f.default};" in text and cls.name in text, f"{cls.name}.{f.name}"
            assert f.metadata.get("help"), f"{cls.name}.{f.name} has no help text"


def test_settings_are_typed_like_the_option_default():
    assert parse_setting("pssm.splits=4") == ("pssm", "splits", 4)
    assert parse_setting("shadow_map.filter=pcf") == ("shadow_map", "filter", "pcf")
    assert parse_setting("shadow_map.constant_bias=0.25") == ("shadow_map", "constant_bias", 0.25)


@pytest.mark.parametrize("text", ["pssm.splits", "nosuch.size=1", "pssm.nosuch=1", "pssm.splits=four"])
def test_bad_settings_are_named(text):
    with pytest.raises(ValueError, match=text.split("=")[0].split(".")[0]):
        parse_setting(text)


def test_boolean_settings_accept_true_false_and_refuse_anything_else():
    assert parse_setting("ssao.blur=false")[2] is False and parse_setting("ssao.blur=Yes")[2] is True
    with pytest.raises(ValueError, match="not true or false"):
        parse_setting("ssao.blur=flase")


def test_docs_techniques_md_is_generated_from_the_options_dataclasses():
    from hybrid.techniques.catalogue import markdown

    committed = (Path(__file__).resolve().parents[1] / "docs" / "techniques.md").read_text()
    assert committed == markdown(), "docs/techniques.md is stale: python -m hybrid.techniques.catalogue > docs/techniques.md"


def test_the_readmes_technique_table_names_every_registered_technique():
    import re

    readme = (Path(__file__).resolve().parents[1] / "README.md").read_text()
    listed = {name for row in re.findall(r"^\| (`[^|]+`) \|", readme, re.M) for name in re.findall(r"`(\w+)`", row)}
    missing = [cls.name for cls in registered() if cls.name not in listed and not cls.name.startswith("user_")]
    assert not missing, f"README.md's technique table lacks {missing}"
