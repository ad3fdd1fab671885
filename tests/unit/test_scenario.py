"""Tests of crushsim.scenario: parsing, defaults, round trip, speeds and one-line error messages."""

import dataclasses
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from crushsim import scenario
from crushsim.scenario import ScenarioError, Speed, dump, load, loads
from helpers import SCENARIOS

BAD_DIR = Path(__file__).parents[1] / "data" / "bad_scenarios"

MINIMAL = """
[run]
name = "oedo_min"
protocol = "oedometer"

[box]
width = 0.05
height = 0.1

[disks]
count = 120
radius = 0.003

[oedometer]
stop_strain = 0.2
"""

# file in tests/data/bad_scenarios -> substrings its one-line message must contain
BAD_EXPECTED = {
    "two_protocol_tables.toml": ["[direct_shear] given but run.protocol = 'oedometer'"],
    "typo_key.toml": ["unknown key 'raduis' in [disks]; did you mean 'radius'?"],
    "typo_table.toml": ["unknown table [gravty]; did you mean [gravity]?"],
    "unknown_table_far.toml": ["unknown table [xyzzy]", "valid tables", "[gravity]"],
    "count_not_integer.toml": ["[disks] count = 1.5: expected an integer"],
    "negative_radius.toml": ["[disks] radius = -0.003: must be > 0", "m"],
    "nan_radius.toml": ["[disks] radius = nan", "finite"],
    "alpha_out_of_range.toml": ["[damping] alpha = 1.5: must be in [0, 1)"],
    "speed_bare_number.toml": ["[oedometer] wall_speed", '"1e-7 m/step"', '"0.025 m/s"'],
    "speed_no_unit_string.toml": ["[oedometer] wall_speed = '1e-7'", "needs a unit"],
    "speed_wrong_unit.toml": ["[oedometer] wall_speed", "'mm/step'", "m/step, m/s"],
    "missing_radius.toml": ["[disks] missing required key 'radius'", "mean disk radius, m"],
    "missing_box_table.toml": ["missing table [box]"],
    "wrong_protocol_name.toml": ["[run] protocol = 'oedometr'", "'oedometer'"],
    "missing_protocol_table.toml": ["missing table [oedometer]", "run.protocol = 'oedometer'"],
    "disks_cannot_fit.toml": ["[disks] count = 100000", "cannot fit at all", "0.05 m x 0.1 m",
                              "at most 160"],
    "disk_wider_than_box.toml": ["[disks] radius = 0.03", "[box] width = 0.05"],
    "toml_syntax_error.toml": ["not valid TOML", "line 3"],
    "bool_for_number.toml": ["[gravity] g = true: expected a number"],
    "string_for_number.toml": ["[disks] kn = '1e8': expected a number"],
    "no_stop_condition.toml": ["[oedometer]", "stop_force", "stop_strain"],
    "stop_strain_out_of_range.toml": ["[oedometer] stop_strain = 1.0: must be in (0, 1)"],
    "bad_run_name.toml": ["[run] name = 'my run'"],
    "key_outside_table.toml": ["seed = 3", "outside any table", "[run]"],
    "negative_seed.toml": ["[run] seed = -1: must be >= 0"],
    "table_as_value.toml": ["gravity = 9.8", "[gravity] must be a table"],
    "pile_wider_than_box.toml": ["[pile] width = 0.3", "narrower than [box] width = 0.2 m"],
    "footing_deeper_than_box.toml": ["[footing] embedment = 0.6", "[box] height = 0.5 m"],
    "sleepers_wider_than_box.toml": ["[ballast] sleepers", "= 2.1 m", "[box] width = 1.5 m"],
    "wheel_no_room.toml": ["[pavement] wheel_margin = 0.12", "lower wheel_margin"],
    "tip_angle_90.toml": ["[pile] tip_angle = 90.0: must be in (0, 90)"],
    "cycles_zero.toml": ["[ballast] cycles = 0: must be >= 1"],
    "wheel_speed_unit.toml": ["[pavement] wheel_speed = '36 km/h'", "m/step, m/s"],
    "compact_to_above_one.toml": ["[footing] compact_to = 1.2: must be in (0, 1]"],
    "zero_box_width.toml": ["[box] width = 0.0: must be > 0"],
    "zero_count.toml": ["[disks] count = 0: must be >= 1"],
    "negative_density.toml": ["[disks] density = -2500.0: must be > 0"],
    "negative_friction.toml": ["[walls] mu = -0.1: must be >= 0"],
    "fixed_dt_negative.toml": ["[numerics] dt = -1e-06: must be >= 1e-12"],
    "zero_skin.toml": ["[numerics] skin_over_radius = 0.0: must be > 0"],
    "history_every_zero.toml": ["[output] history_every = 0: must be >= 1"],
    "bool_for_integer.toml": ["[disks] count = true: expected an integer"],
    "array_for_number.toml": ["[disks] radius = [0.003, 0.004]: expected a number"],
    "ring_shear_without_periodic.toml": ["'ring_shear' needs a [periodic] table", "add [periodic]"],
    "weibull_zero.toml": ["[breakage] weibull_modulus = 0.0: must be > 0"],
    "viscous_without_table.toml": ["[contact] damping = 'viscous'", "no [viscous] table",
                                   "add [viscous]", "damping = 'none'"],
    "contact_none_with_viscous.toml": ["[contact] damping = 'none'", "[viscous] table",
                                       "remove [viscous]"],
    "empty_file.toml": ["missing table [run]"],
    "not_utf8.toml": ["not UTF-8 text (byte 0xe9", "save the scenario file as UTF-8"],
    "speed_subnormal.toml": ["[oedometer] wall_speed = '5e-324 m/step'",
                             "at least 1e-15 m/step", "1e12 steps"],
    "seed_beyond_int64.toml": ["[run] seed = 1000000000000000000000000000000",
                               "at most 2^63 - 1"],
    "fragment_delay_overflow.toml": ["[breakage] fragment_delay = 10000000000000000000",
                                     "64-bit integer"],
    "threads_overflow.toml": ["[numerics] threads = 10000000000000000000", "64-bit integer"],
    "run_name_too_long.toml": ["[run] name = 'aaaa", "300 characters; use at most 100"],
    "nested_too_deep.toml": ["nested too deep", "at most 8 levels"],
    "stiffness_overflow.toml": ["[disks] kn = 1e+300", "the timestep would be 0 s",
                                "lower the stiffnesses"],
    "periodic_for_oedometer.toml": ["[periodic] given, but run.protocol = 'oedometer'",
                                    "remove [periodic]"],
    "too_many_disks.toml": ["[disks] count = 1000000000", "more than the 10000000 disks",
                            "GB"],
    "fixed_dt_tiny.toml": ["[numerics] dt = 1e-300: must be >= 1e-12", "could not move"],
    "speed_too_slow_m_per_s.toml": ["[oedometer] wall_speed = '1e-20 m/s'",
                                    "at least 1e-12 m/s"],
    "long_unknown_key.toml": ["unknown key 'kkkk", "...", "valid keys"],
    "unknown_protocol_study.toml": ["[run] protocol = 'triaxial': must be one of", "'pile'"],
}


def with_lines(text: str, table: str, *lines: str) -> str:
    """MINIMAL with extra lines appended to a table (created at the end if absent)."""
    header = f"[{table}]\n"
    if header not in text:
        return text + "\n" + header + "\n".join(lines) + "\n"
    return text.replace(header, header + "\n".join(lines) + "\n")


def test_minimal_defaults_filled():
    sc = loads(MINIMAL)
    assert sc.run == scenario.Run(name="oedo_min", protocol="oedometer", seed=0)
    assert sc.box == scenario.Box(width=0.05, height=0.1)
    assert sc.disks.count == 120 and sc.disks.radius == 0.003
    assert sc.disks.radius_spread == 0.0 and sc.disks.density == 2500.0
    assert (sc.disks.kn, sc.disks.ks, sc.disks.mu) == (1e8, 1e8, 0.7)
    assert (sc.walls.kn, sc.walls.ks, sc.walls.mu) == (1e9, 1e9, 0.7)
    assert sc.numerics == scenario.Numerics(safety=0.2, dt=None, skin_over_radius=0.5,
                                            max_overlap_over_radius=1.0, max_energy_error=0.05, threads=0)
    assert sc.settle == scenario.Settle(ratio=1e-3, max_steps=5_000_000, check_every=1000)
    assert sc.output == scenario.Output(history_every=200, snapshot_every=20_000)
    assert sc.oedometer.wall_speed == Speed(1e-7, "m/step")
    assert sc.oedometer.stop_strain == 0.2 and sc.oedometer.stop_force is None
    assert sc.oedometer.gap_over_radius == 0.5


def test_mode_tables_off_when_omitted_and_defaults_when_empty():
    off = loads(MINIMAL)
    assert off.gravity is None and off.damping is None and off.viscous is None
    text = MINIMAL + "\n[gravity]\n\n[damping]\n\n[viscous]\n"
    on = loads(text)
    assert on.gravity == scenario.Gravity(g=9.8)
    assert on.damping == scenario.Damping(alpha=0.7)
    assert on.viscous == scenario.Viscous(beta_n=0.05)


def test_ints_accepted_for_floats():
    sc = loads(with_lines(MINIMAL, "disks", "density = 2600", "mu = 0"))
    assert sc.disks.density == 2600.0 and isinstance(sc.disks.density, float)
    assert sc.disks.mu == 0.0 and isinstance(sc.disks.mu, float)


def test_all_fields_documented():
    for cls in [scenario.Scenario, *scenario.tables().values()]:
        for f in dataclasses.fields(cls):
            assert f.metadata.get("doc"), f"{cls.__name__}.{f.name} has no doc"


def test_a_study_table_is_read_by_the_studys_name_and_none_for_the_others():
    sc = loads(MINIMAL)
    assert sc.oedometer is sc.study and sc.oedometer.stop_strain == 0.2
    assert sc.pile is None and sc.ballast is None
    with pytest.raises(AttributeError):
        sc.no_such_table  # noqa: B018


def test_round_trip_full():
    text = with_lines(MINIMAL, "oedometer", "stop_force = 2.5e4", 'wall_speed = "0.025 m/s"')
    text += "\n[gravity]\ng = 9.81\n\n[numerics]\ndt = 1e-6\n\n[viscous]\n"
    sc = loads(text)
    out = dump(sc)
    assert loads(out) == sc
    assert 'wall_speed = "0.025 m/s"' in out and "dt = 1e-06" in out
    assert "[damping]" not in out  # mode table off -> omitted


def test_dump_omits_none_keys_and_writes_defaults():
    out = dump(loads(MINIMAL))
    assert "stop_force" not in out and "\ndt =" not in out
    assert "[walls]" in out and "kn = 1000000000.0" in out
    assert 'wall_speed = "1e-07 m/step"' in out


def test_round_trip_after_replace():
    sc = loads(MINIMAL)
    sc2 = dataclasses.replace(sc, damping=scenario.Damping(alpha=0.3),
                              disks=dataclasses.replace(sc.disks, radius_spread=0.25))
    assert loads(dump(sc2)) == sc2


@settings(max_examples=40, deadline=None)
@given(
    count=st.integers(1, 50),
    radius=st.floats(1e-4, 4e-3),
    spread=st.floats(0.0, 0.5),
    alpha=st.floats(0.0, 0.999),
    speed=st.floats(1e-12, 1e3),
    seed=st.integers(0, 2**63 - 1),
)
def test_round_trip_property(count, radius, spread, alpha, speed, seed):
    sc = loads(MINIMAL)
    sc = dataclasses.replace(
        sc,
        run=dataclasses.replace(sc.run, seed=seed),
        disks=dataclasses.replace(sc.disks, count=count, radius=radius, radius_spread=spread),
        damping=scenario.Damping(alpha=alpha),
        study=dataclasses.replace(sc.oedometer, wall_speed=Speed(speed, "m/s")),
    )
    assert loads(dump(sc)) == sc


def test_speed_parse_and_convert():
    s = Speed.parse("1e-7 m/step")
    assert s == Speed(1e-7, "m/step")
    assert str(s) == "1e-07 m/step"
    assert s.per_second(2e-6) == pytest.approx(0.05)
    v = Speed.parse("0.025 m/s")
    assert v == Speed(0.025, "m/s") and str(v) == "0.025 m/s"
    assert v.per_second(1.0) == 0.025 and v.per_second(1e-9) == 0.025
    assert Speed.parse(" 5e-8m/step ") == Speed(5e-8, "m/step")
    assert Speed.parse(str(Speed(1 / 3, "m/s"))) == Speed(1 / 3, "m/s")


@pytest.mark.parametrize("text", ["fast m/s", "-1 m/s", "0 m/step", "1e-7", "1e-7 mm/s", ""])
def test_speed_parse_rejects(text):
    with pytest.raises(ValueError):
        Speed.parse(text)


def test_speed_per_second_needs_dt0():
    with pytest.raises(ValueError):
        Speed(1e-7, "m/step").per_second(0.0)


def test_bad_files_all_listed():
    assert sorted(p.name for p in BAD_DIR.glob("*.toml")) == sorted(BAD_EXPECTED)
    assert len(BAD_EXPECTED) >= 40


@pytest.mark.parametrize("name", sorted(BAD_EXPECTED))
def test_bad_file_raises_one_line_message(name):
    path = BAD_DIR / name
    with pytest.raises(ScenarioError) as info:
        load(path)
    message = str(info.value)
    assert "\n" not in message and len(message) < 700  # one line, never a file echoed
    assert message.startswith(f"{path}: ")
    for expected in BAD_EXPECTED[name]:
        assert expected in message, f"{expected!r} not in {message!r}"


def test_loads_source_name_in_message():
    with pytest.raises(ScenarioError, match=r"^<string>: missing table \[run\]"):
        loads("")
    with pytest.raises(ScenarioError, match=r"^mine.toml: "):
        loads("[run]\n", source="mine.toml")


def test_scenario_error_is_value_error():
    assert issubclass(ScenarioError, ValueError)


def test_another_studys_table_is_refused():
    text = MINIMAL.replace('protocol = "oedometer"', 'protocol = "pile"') + "\n[pile]\n"
    with pytest.raises(ScenarioError, match=r"\[oedometer\] given but run.protocol = 'pile'"):
        loads(text)


def test_unreadable_file(tmp_path):
    with pytest.raises(ScenarioError, match="cannot read"):
        load(tmp_path / "nope.toml")


def test_spread_enters_fit_check():
    # 160 equal disks fit 0.05 x 0.1 (densest packing); a wide spread raises the mean area
    ok = MINIMAL.replace("count = 120", "count = 160")
    assert loads(ok).disks.count == 160
    with pytest.raises(ScenarioError, match="cannot fit at all"):
        loads(with_lines(ok, "disks", "radius_spread = 0.5"))


def test_both_direct_shear_files_differ_only_in_the_normal_force():
    low, high = load(SCENARIOS / "direct_shear.toml"), load(
        SCENARIOS / "direct_shear_high.toml")
    assert (low.direct_shear.normal_force, high.direct_shear.normal_force) == (1.6e4, 3e4)
