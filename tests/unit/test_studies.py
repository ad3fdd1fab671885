"""The registry (crushsim.study) is the one table of the studies: every layer reads it."""

import dataclasses
import importlib
from pathlib import Path

from crushsim.accuracy import variants
from crushsim.analysis import document
from crushsim.scenario import Speed, tables
from crushsim.study import registry

PROTOCOLS = Path(__file__).parents[2] / "crushsim" / "protocols"


def test_every_study_module_registers_one_study_under_its_own_name():
    studies = registry()
    modules = sorted(p.stem for p in PROTOCOLS.glob("*.py")
                     if "\nSTUDY = register(Study(" in p.read_text())
    assert sorted(studies) == modules
    for name, study in studies.items():
        assert study.name == study.protocol == name
        assert importlib.import_module(f"crushsim.protocols.{name}").STUDY is study


def test_the_scenario_tables_are_the_general_ones_and_each_studys():
    every = tables()
    for name, study in registry().items():
        assert every[name] is study.table
        assert dataclasses.is_dataclass(study.table)
        assert all(f.metadata.get("doc") for f in dataclasses.fields(study.table))


def test_each_record_names_a_speed_key_of_its_scenario_table():
    for name, study in registry().items():
        speed = {f.name: f.type for f in dataclasses.fields(study.table)}[study.loading_speed]
        assert speed in (Speed, "Speed"), (name, study.loading_speed)


def test_the_figures_name_only_history_columns_or_derived_ones():
    for study in registry().values():
        for spec in study.figures:
            columns = {p.x.column for p in spec.panels} | {c.column for p in spec.panels
                                                          for c in p.curves}
            assert set(spec.needs) <= columns | set(study.derived), spec.suffix


def test_the_document_lists_the_studies_in_the_registry_order():
    assert list(document.titles()) == list(registry())
    assert {p for p, s in registry().items() if s.compression is not None} == {"oedometer",
                                                                               "biaxial"}


def test_the_study_ladder_speeds_up_the_records_loading_speed():
    from helpers import tiny_text

    from crushsim.scenario import loads

    sc = loads(tiny_text())
    key = registry()["oedometer"].loading_speed
    speeds = [getattr(v.scenario.oedometer, key).value for v in variants(sc)
              if v.control == "speed"]
    base = getattr(sc.oedometer, key).value
    assert speeds == [base * f for f in (2.0, 5.0, 10.0)]
