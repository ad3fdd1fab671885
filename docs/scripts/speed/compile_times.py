"""A cold compile of the step loop, function by function: a run of 10 steps of the oedometer
with numba's compile events recorded (each function's own time, its time with the callees it
compiled, and how many versions of it were compiled). Give it an empty cache folder:

    NUMBA_CACHE_DIR=$(mktemp -d) python docs/scripts/speed/compile_times.py
"""
import collections
import sys
import tempfile
import time
from pathlib import Path

from numba.core import event

ROOT = Path(__file__).resolve().parents[3]
stack: list = []
own: collections.Counter = collections.Counter()
total: collections.Counter = collections.Counter()
count: collections.Counter = collections.Counter()


class Compiles(event.Listener):
    def on_start(self, ev):
        stack.append((ev.data["dispatcher"].py_func.__qualname__, time.perf_counter(), 0.0))

    def on_end(self, ev):
        name, t0, children = stack.pop()
        spent = time.perf_counter() - t0
        own[name] += spent - children
        total[name] += spent
        count[name] += 1
        if stack:
            parent, t_parent, c = stack[-1]
            stack[-1] = (parent, t_parent, c + spent)


def main() -> None:
    event.register("numba:compile", Compiles())
    t0 = time.perf_counter()
    from crushsim.cli import app
    out = Path(tempfile.mkdtemp()) / "compile.h5"
    sys.argv = ["crushsim", "run", str(ROOT / "scenarios" / "oedometer.toml"), "--output",
                str(out), "--no-plots", "--max-steps", "10", "--quiet"]
    try:
        app()
    except SystemExit:
        pass
    print(f"the whole run: {time.perf_counter() - t0:.1f} s")
    print("  own s  with callees s  versions  function")
    for name, seconds in own.most_common(25):
        print(f"{seconds:7.2f}  {total[name]:14.2f}  {count[name]:8d}  {name}")


if __name__ == "__main__":
    main()
