"""One meaning for `run`: a plain run prepares its sample as the twins' sample is recorded
(breakage off, the construction stages comparing forces with the scenario's strength law), then
loads it with breakage on, so that `run FILE` gives the crushable twin of `run FILE --twins`
bit for bit. The plain file holds its preparation too (stage rows, snapshots) before the
twin's part.

The case: the high-stress direct shear, settled roughly and sheared 2 mm (seconds), whose
consolidation to 3e4 N breaks disks when breakage is on (the old meaning of a plain run: 3 of
the 5 breaks of a full run happened there); with the twins' meaning the breaks all fall in the
shear.
"""

import h5py
import numpy as np
import pytest

from crushsim.engine import Simulation
from crushsim.runner import read_sample, run_scenario, run_twins
from crushsim.scenario import loads
from crushsim.study import registry
from helpers import SCENARIOS

SETTINGS = "\n[settle]\nratio = 0.05\n"  # a rough settle: the consolidation does the rest

#: /run attrs a plain run and the crushable twin may differ in: timings (and the thread
#: switches they decide), the step counts (a plain run counts its preparation too) and what
#: names the twin's recorded sample
NOT_COMPARED = {"wall_seconds", "kernel_seconds", "compile_seconds", "thread_switches", "steps",
                "particle_steps", "sample", "sample_sha256", "twin"}

#: attrs of /history/stage that list the stages each code covered: a plain run's list begins
#: with the preparation's (code 0), then the twin's
STAGE_LISTS = frozenset({"stage_codes", "stage_names"})


def scenario_text() -> str:
    text = (SCENARIOS / "direct_shear_high.toml").read_text()
    assert "shear_distance = 0.005" in text
    return text.replace("shear_distance = 0.005", "shear_distance = 0.002") + SETTINGS


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """(plain run file, crushable twin file, the twins' sample file), each run once."""
    sc = loads(scenario_text())
    plain = tmp_path_factory.mktemp("plain") / "shear.h5"
    run_scenario(sc, plain, plots=False)
    twins = tmp_path_factory.mktemp("twins") / "shear.h5"
    run_twins(sc, twins, plots=False)
    return plain, twins, twins.with_name("shear_sample.h5")


def _items(path):
    """{name: (dataset value or None for a group, attrs)} of every object in the file."""
    found = {"": (None, {})}
    with h5py.File(path, "r") as f:
        found[""] = (None, dict(f.attrs))
        f.visititems(lambda name, obj: found.__setitem__(
            name, (obj[()] if isinstance(obj, h5py.Dataset) else None, dict(obj.attrs))))
    return found


def _same(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return (a.dtype == b.dtype and a.shape == b.shape
            and np.array_equal(a, b, equal_nan=a.dtype.kind == "f"))


def _same_attrs(a: dict, b: dict, skip=frozenset()) -> list[str]:
    keys = (set(a) | set(b)) - skip
    return sorted(k for k in keys if k not in a or k not in b or not _same(a[k], b[k]))


def _snapshots(items) -> list[str]:
    return sorted(n for n in items if n.startswith("snapshots/") and n.count("/") == 1)


def test_a_plain_run_is_the_crushable_twin_bit_for_bit(runs):
    """Every dataset and attribute of the crushable twin's file is in the plain run's: the
    history rows, events and snapshots from the sample's step on (the plain file's last rows,
    its last snapshots), the /run attrs but timings, step counts and the sample's name."""
    plain, twin, _ = runs
    p, t = _items(plain), _items(twin)
    offset = len(_snapshots(p)) - len(_snapshots(t))  # the preparation's snapshots come first
    assert offset > 0

    def plain_name(name: str) -> str:
        if name.startswith("snapshots/"):
            head, _, rest = name[len("snapshots/"):].partition("/")
            index = _snapshots(t).index(f"snapshots/{head}")
            return "/".join(filter(None, (_snapshots(p)[index + offset], rest)))
        return name

    differ, compared = [], 0
    for name, (value, attrs) in t.items():
        other = plain_name(name)
        assert other in p, f"{name} of the twin is not in the plain run's file"
        pvalue, pattrs = p[other]
        skip = NOT_COMPARED if name == "run" else frozenset()
        if name == "history/stage":  # the stages each code covered: the preparation's first
            skip = STAGE_LISTS
            n = len(attrs["stage_codes"])
            assert (pattrs["stage_codes"][:-n] == 0).all()
            differ += [f"{name} attr {k}" for k in STAGE_LISTS
                       if list(attrs[k]) != list(pattrs[k][len(pattrs[k]) - n:])]
        differ += [f"{name} attr {k}" for k in _same_attrs(attrs, pattrs, skip)]
        if value is None:
            continue
        compared += 1
        if name.startswith(("history/", "events/")):  # the preparation's rows come first
            pvalue = pvalue[len(pvalue) - len(value):]
        if not _same(value, pvalue):
            differ.append(name)
    assert not differ, differ
    assert compared > 100  # the history columns, events, snapshot arrays
    assert set(t["run"][1]) - set(p["run"][1]) <= NOT_COMPARED
    # what the plain file holds besides: its preparation's snapshots, nothing else
    twins_names = {plain_name(n) for n in t}
    extra = {n.split("/")[1] for n in p if n not in twins_names}
    assert extra == {s.split("/")[1] for s in _snapshots(p)[:offset]}


def test_the_preparation_is_recorded_with_breakage_off_and_the_loading_breaks(runs):
    plain, twin, sample = runs
    prepared_at = int(read_sample(sample)[3]["step"])
    with h5py.File(plain, "r") as f:
        h = {k: f["history"][k][()] for k in ("step", "stage", "n_broken")}
        breaks = f["events/breakage/step"][()]
        assert int(f["run"].attrs["n_broken"]) == len(breaks) > 0
    prep = h["step"] <= prepared_at
    assert prep.any() and (h["stage"][prep] == 0).all() and (h["n_broken"][prep] == 0).all()
    # every break in the shear, the first at its first step: the consolidated sample holds a
    # disk beyond its strength, which breakage on in the preparation would have broken there
    assert (breaks >= prepared_at).all() and (breaks > prepared_at).any()
    with h5py.File(twin, "r") as f:
        assert f["history/step"][0] > prepared_at
    assert not [p.name for p in plain.parent.iterdir() if "sample" in p.name]  # none written


def test_this_preparation_would_break_disks_with_breakage_on():
    """The case tests the meaning: consolidated with breakage on (what a plain run did), its
    sample breaks disks before the shear begins."""
    sc = loads(scenario_text())
    protocol = registry()[sc.run.protocol]
    sim = Simulation(sc, *protocol.build(sc))
    sim.run_stages(protocol.prepare(sc))
    assert sim.n_broken > 0
