"""Atomic writes: a failed write leaves nothing behind, a good one replaces."""

import pytest

from hybrid.report.atomic import atomic_path, atomic_write_bytes, atomic_write_text


class Interrupted(Exception):
    pass


def test_failing_block_leaves_no_file_and_no_temp(tmp_path):
    target = tmp_path / "report.exr"
    with pytest.raises(Interrupted):
        with atomic_path(target) as temp:
            temp.write_bytes(b"half a report")
            raise Interrupted
    assert list(tmp_path.iterdir()) == []


def test_failure_leaves_existing_file_untouched(tmp_path):
    target = tmp_path / "metrics.json"
    target.write_text("old")
    with pytest.raises(Interrupted):
        with atomic_path(target) as temp:
            temp.write_text("new")
            raise Interrupted
    assert target.read_text() == "old"
    assert list(tmp_path.iterdir()) == [target]


def test_success_replaces_existing_file(tmp_path):
    target = tmp_path / "metrics.json"
    target.write_text("old")
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n"
    assert list(tmp_path.iterdir()) == [target]


def test_temp_file_is_next_to_target_with_its_extension(tmp_path):
    target = tmp_path / "preview.png"
    with atomic_path(target) as temp:
        assert temp.parent == tmp_path
        assert temp.suffix == ".png"
        temp.write_bytes(b"png")
    assert target.read_bytes() == b"png"


def test_creates_parent_folders(tmp_path):
    target = tmp_path / "a" / "b" / "data.bin"
    atomic_write_bytes(target, b"\x00\x01")
    assert target.read_bytes() == b"\x00\x01"


def test_text_is_written_without_newline_translation(tmp_path):
    target = tmp_path / "t.txt"
    atomic_write_text(target, "a\nb\n")
    assert target.read_bytes() == b"a\nb\n"
