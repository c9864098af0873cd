"""The resource grammar: every name built by hybrid.core.names parses back into its parts."""

from hypothesis import given
from hypothesis import strategies as st

from hybrid.core import names

LIGHT = st.from_regex(r"[A-Za-z0-9][A-Za-z0-9_-]{0,8}", fullmatch=True)
WORD = st.from_regex(r"[a-z][a-z0-9_-]{0,8}", fullmatch=True)
SUBJECT = st.lists(WORD, min_size=1, max_size=3).map(".".join)


@given(SUBJECT, WORD, st.none() | LIGHT)
def test_a_resource_parses_back_into_subject_what_and_light(subject, what, light):
    parsed = names.parse(names.resource(subject, what, light))
    assert (parsed.subject, parsed.what, parsed.light) == (subject, what, light)


@given(WORD, LIGHT, WORD)
def test_a_per_light_resource_belongs_to_its_result_key(subject, light, what):
    assert names.parse(names.resource(subject, what, light)).key == names.result_key(subject, light)


def test_the_documented_examples():
    assert names.resource("shadow_map", "visibility", "sun") == "shadow_map:sun.visibility"
    assert names.parse("truth.ao.cosine.stderr") == names.Name("truth.ao.cosine", "stderr")
    assert names.parse("shadow_map:sun") == names.Name("shadow_map", None, "sun")
    assert names.receivers("sun") == "light:sun.receivers"
    assert names.file_stem("shadow_map:sun.d") == "shadow_map-sun.d"


def test_the_truth_is_named_so_whatever_it_measures():
    from hybrid.core import names

    assert all(names.is_truth(text) for text in ("truth", "truth:sun", "truth:sun.visibility", "truth.ao", "truth.ao.cosine.ao"))
    assert not any(names.is_truth(text) for text in ("shadow_map:sun", "gtao", "truthy", "light:truth.receivers"))
