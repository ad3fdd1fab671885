"""Random scenario documents never give a traceback: a Scenario or one ScenarioError line."""

import dataclasses
import tomllib
from pathlib import Path

import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from crushsim.scenario import Scenario, ScenarioError, loads, tables

ROOT = Path(__file__).parents[2]


TABLES = {name: [k.name for k in dataclasses.fields(cls)] for name, cls in tables().items()}
VALID = [tomllib.loads(p.read_text()) for p in sorted((ROOT / "scenarios").glob("*.toml"))]

values = st.one_of(
    st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(), st.text(max_size=12),
    st.sampled_from(["1e-7 m/step", "0.02 m/s", "5 mm/step", "oedometer", "ring_shear", "pile"]),
    st.lists(st.integers(0, 5), max_size=3),
)
names = st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=10)
keys = st.one_of(st.sampled_from(sorted({k for ks in TABLES.values() for k in ks})), names)
documents = st.dictionaries(st.one_of(st.sampled_from(sorted(TABLES)), names),
                            st.dictionaries(keys, values, max_size=6), max_size=8)


def outcome(doc: dict) -> None:
    """loads() of the document returns a Scenario or raises one one-line ScenarioError."""
    try:
        text = tomli_w.dumps(doc)
    except (TypeError, ValueError):  # not representable in TOML
        return
    try:
        sc = loads(text)
    except ScenarioError as e:
        assert "\n" not in str(e) and str(e).startswith("<string>: ")
    else:
        assert isinstance(sc, Scenario)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(documents)
def test_random_documents(doc):
    outcome(doc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(VALID), st.data())
def test_one_value_of_a_real_scenario_changed(valid, data):
    doc = {t: dict(v) for t, v in valid.items()}
    table = data.draw(st.sampled_from(sorted(doc)))
    key = data.draw(st.one_of(st.sampled_from(sorted(doc[table]) or ["x"]), keys))
    doc[table][key] = data.draw(values)
    outcome(doc)
