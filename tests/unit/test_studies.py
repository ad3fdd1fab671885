"""The study records (analysis.studies) are the one table of the studies that analysis reads."""

import dataclasses
import typing

from crushsim.accuracy import variants
from crushsim.analysis import document
from crushsim.analysis.studies import STUDIES
from crushsim.protocols import PROTOCOLS
from crushsim.scenario import PROTOCOL_NAMES, Scenario, Speed


def test_every_protocol_has_one_record_and_every_record_a_protocol():
    assert set(STUDIES) == set(PROTOCOLS) == set(PROTOCOL_NAMES)
    assert all(study.protocol == name for name, study in STUDIES.items())


def test_each_record_names_a_speed_key_of_its_scenario_table():
    tables = {f.name: f.type for f in dataclasses.fields(Scenario)}
    for name, study in STUDIES.items():
        table = next(a for a in typing.get_args(tables[name]) if a is not type(None))
        speed = {f.name: f.type for f in dataclasses.fields(table)}[study.loading_speed]
        assert speed in (Speed, "Speed"), (name, study.loading_speed)


def test_the_document_lists_the_studies_in_the_records_order_with_their_figures():
    assert list(document.STUDIES) == list(STUDIES)
    assert all(document.KEY_FIGURES[p] == list(s.key_figures) for p, s in STUDIES.items())
    assert {p for p, s in STUDIES.items() if s.compression is not None} == {"oedometer",
                                                                            "biaxial"}


def test_the_study_ladder_speeds_up_the_records_loading_speed():
    from helpers import tiny_text

    from crushsim.scenario import loads

    sc = loads(tiny_text())
    speeds = [getattr(v.scenario.oedometer, STUDIES["oedometer"].loading_speed).value
              for v in variants(sc) if v.control == "speed"]
    base = getattr(sc.oedometer, STUDIES["oedometer"].loading_speed).value
    assert speeds == [base * f for f in (2.0, 5.0, 10.0)]
