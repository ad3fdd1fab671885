"""The bench's ratios within a round (crushsim.bench.round_ratios): each round's own quotient,
and their median, never a quotient of medians taken from different rounds; and its competing
process, which must not outlive it; its probe of the machine's two cores; and the host's steal."""
import os
import signal
import subprocess
import sys
import time

import numba
import pytest

from crushsim.bench import (HOST_PROBES, alternate, alternated_ratios, cpu_ticks, host_cores,
                            round_ratios, small_simulation, stolen)


def test_ratios_are_taken_within_each_round():
    # a slow spell in round 2 slows both runs of that round, a disturbed two-thread run in
    # round 3 only that run: the quotient of the medians (13 / 10 = 1.30) is not what two
    # threads give in any round, the median of the rounds' quotients is (1.80)
    rounds = {"B1 dense bed": [
        {"crushsim 1": 10.0, "crushsim 2": 18.0, "LAMMPS 1": 5.0, "LAMMPS 2": 9.0},
        {"crushsim 1": 5.0, "crushsim 2": 9.5, "LAMMPS 1": 2.5, "LAMMPS 2": 4.0},
        {"crushsim 1": 12.0, "crushsim 2": 13.0, "LAMMPS 1": 6.0, "LAMMPS 2": 10.0},
    ]}
    threads, one, two, lammps = round_ratios(rounds)
    assert threads == ("B1 dense bed, 2 threads / 1 thread, by round: 1.80 1.90 1.08 "
                       "(median 1.80; mean 1.59, 95 % CI [0.49, 2.70])")
    assert one == ("B1 dense bed, crushsim / LAMMPS, 1 thread / 1 rank, by round: "
                   "2.00 2.00 2.00 (median 2.00; mean 2.00, 95 % CI [2.00, 2.00])")
    assert two == ("B1 dense bed, crushsim / LAMMPS, 2 threads / 2 ranks, by round: "
                   "2.00 2.38 1.30 (median 2.00; mean 1.89, 95 % CI [0.54, 3.25])")
    # the machine's own scaling in each round, as LAMMPS met it: what two threads are held to
    assert lammps == ("B1 dense bed, LAMMPS, 2 ranks / 1 rank, by round: 1.80 1.60 1.67 "
                      "(median 1.67; mean 1.69, 95 % CI [1.44, 1.94])")


def test_without_lammps_only_the_thread_ratio():
    rounds = {"B2 crushed bed": [{"crushsim 1": 10.0, "crushsim 2": 15.0}]}
    assert round_ratios(rounds) == [
        "B2 crushed bed, 2 threads / 1 thread, by round: 1.50 (median 1.50)"]


@pytest.mark.parametrize("rounds", [{}, {"B1 dense bed": []}])
def test_no_rounds_no_lines(rounds):
    assert round_ratios(rounds) == []


def test_the_busy_case_compares_the_automatic_choice_with_one_thread_by_round():
    # B5's rounds: one thread, two fixed threads and the automatic choice beside a busy loop
    rounds = {"B5 busy B1": [
        {"crushsim 1": 10.0, "crushsim 2": 5.0, "crushsim auto": 9.9},
        {"crushsim 1": 8.0, "crushsim 2": 4.4, "crushsim auto": 8.4},
        {"crushsim 1": 12.0, "crushsim 2": 6.6, "crushsim auto": 12.6},
    ]}
    assert round_ratios(rounds) == [
        "B5 busy B1, 2 threads / 1 thread, by round: 0.50 0.55 0.55 (median 0.55; mean 0.53, "
        "95 % CI [0.46, 0.61])",
        "B5 busy B1, automatic choice / 1 thread, by round: 0.99 1.05 1.05 (median 1.05; mean "
        "1.03, 95 % CI [0.94, 1.12])"]
    # and what the automatic choice did in each round's run, where the rounds hold it
    for r, (trials, switches) in zip(rounds["B5 busy B1"], [(1, 1), (2, 1), (1, 1)]):
        r.update({"auto trials": trials, "auto switches": switches})
    assert round_ratios(rounds)[2] == (
        "B5 busy B1, the automatic choice's trials and switches a run (its first trial falls in "
        "the untimed start), by round: 1/1 2/1 1/1")


def test_alternated_calls_give_one_ratio_a_pair():
    pairs = {"B1 dense bed": [(10.0, 19.0), (8.0, 14.0), (12.0, 22.0)], "B2 crushed bed": []}
    assert alternated_ratios(pairs) == [
        "B1 dense bed, 2 threads / 1 thread, calls alternated in one run: 1.90 1.75 1.83 "
        "(median 1.83; mean 1.83, 95 % CI [1.64, 2.01])"]


def test_alternate_times_one_run_on_one_thread_and_two_in_turn():
    sim = small_simulation(48)  # settled already
    start = sim.step
    pairs = alternate(sim, 3, 100)
    assert len(pairs) == 3 and all(one > 0 and two > 0 for one, two in pairs)
    assert sim.step == start + 200 + 3 * 2 * 100  # one run: the warm-up, then each call in turn


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (gone, or a zombie its new parent has not reaped)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] == "Z"
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_the_competing_process_ends_with_a_bench_killed_outright():
    # SIGKILL runs no clean-up: the context manager's kill never comes, and the busy loop
    # must notice by itself that its parent is gone (it used to burn a core from then on)
    parent = subprocess.Popen(
        [sys.executable, "-c", "import time\nfrom crushsim.bench import competitor\n"
         "with competitor() as busy:\n    print(busy.pid, flush=True)\n    time.sleep(60)"],
        stdout=subprocess.PIPE, text=True)
    busy = int(parent.stdout.readline())
    try:
        assert not _gone(busy)  # it runs while the bench does
        parent.kill()
        parent.wait()
        deadline = time.monotonic() + 5.0
        while not _gone(busy) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _gone(busy)
    finally:  # a loop that failed to notice must not burn a core for the rest of the tests
        if not _gone(busy):
            os.kill(busy, signal.SIGKILL)


def test_the_probes_of_the_machine_s_cores_come_by_round_after_the_ratios():
    rounds = {"B1 dense bed": [
        {"crushsim 1": 10.0, "crushsim 2": 18.0, "host vector loop": 1.98,
         "host memory stream": 1.91},
        {"crushsim 1": 10.0, "crushsim 2": 12.0, "host vector loop": 1.12,
         "host memory stream": 1.87},
    ]}
    assert round_ratios(rounds) == [
        "B1 dense bed, 2 threads / 1 thread, by round: 1.80 1.20 (median 1.50)",
        "B1 dense bed, the machine's two cores, a vector loop, 2 threads / 1 thread, by round: "
        "1.98 1.12 (median 1.55)",
        "B1 dense bed, the machine's two cores, a memory stream, 2 threads / 1 thread, by "
        "round: 1.91 1.87 (median 1.89)"]


def test_a_probe_missing_from_a_round_gives_no_line():
    rounds = {"B1 dense bed": [{"crushsim 1": 10.0, "crushsim 2": 18.0, "host vector loop": 1.9},
                               {"crushsim 1": 10.0, "crushsim 2": 18.0}]}
    assert round_ratios(rounds) == [
        "B1 dense bed, 2 threads / 1 thread, by round: 1.80 1.80 (median 1.80)"]


def test_the_probe_of_the_machine_s_cores_gives_each_probe_a_ratio():
    # its plumbing, on calls a hundred times shorter: a ratio for each probe, and numba's
    # thread count left as it was (what a ratio should be is the bench's to measure)
    before = numba.get_num_threads()
    got = host_cores(pairs=2, scale=0.01)
    assert numba.get_num_threads() == before
    if numba.config.NUMBA_NUM_THREADS < 2:
        assert got == {}
    else:
        assert sorted(got) == sorted(name for name, *_ in HOST_PROBES)
        assert all(0.0 < x < 10.0 for x in got.values())


def test_the_host_s_steal_is_read_from_the_first_line_of_proc_stat(tmp_path):
    stat = tmp_path / "stat"
    # user nice system idle iowait irq softirq steal guest guest_nice (the last two held in
    # user and nice already, so not added again)
    stat.write_text("cpu  2956562 966 87731 940821 4411 0 1331 91323 7 9\n"
                    "cpu0 1 2 3 4 5 6 7 8 0 0\n")
    assert cpu_ticks(stat) == (91323, 2956562 + 966 + 87731 + 940821 + 4411 + 0 + 1331 + 91323)
    stat.write_text("intr 1 2 3\n")
    assert cpu_ticks(stat) is None
    assert cpu_ticks(tmp_path / "none") is None


def test_the_steal_of_a_block_is_its_share_of_the_ticks_that_passed(tmp_path):
    stat = tmp_path / "stat"
    stat.write_text("cpu  100 0 0 900 0 0 0 0 0 0\n")
    got = {}
    with stolen(got, "steal crushsim 2", stat):
        stat.write_text("cpu  260 0 0 1000 0 0 0 40 0 0\n")  # 300 ticks, 40 of them stolen
    assert got == {"steal crushsim 2": pytest.approx(40 / 300)}
    none = {}
    with stolen(none, "steal crushsim 2", tmp_path / "none"):
        pass
    assert none == {}  # not Linux: nothing recorded, nothing made up


def test_the_steal_comes_by_round_in_percent_where_every_round_has_it():
    rounds = {"B1 dense bed": [
        {"crushsim 1": 10.0, "crushsim 2": 18.0, "steal crushsim 1": 0.0,
         "steal crushsim 2": 0.052, "steal LAMMPS 1": 0.01},
        {"crushsim 1": 10.0, "crushsim 2": 12.0, "steal crushsim 1": 0.003,
         "steal crushsim 2": 0.1},
    ]}
    assert round_ratios(rounds) == [
        "B1 dense bed, 2 threads / 1 thread, by round: 1.80 1.20 (median 1.50)",
        "B1 dense bed, the host's steal during crushsim 1, % of the CPUs' time, by round: "
        "0.00 0.30 (median 0.15)",
        "B1 dense bed, the host's steal during crushsim 2, % of the CPUs' time, by round: "
        "5.20 10.00 (median 7.60)"]
