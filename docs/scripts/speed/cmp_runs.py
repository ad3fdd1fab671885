"""Every HDF5 file of one batch's folder against the file of the same name in another: every
dataset and every attribute, bit for bit, but the timings and what names the machine or the
version (``SKIP``); a line a file, "the same" or the entries that differ:

    python docs/scripts/speed/cmp_runs.py results/all OTHER/results/all
"""
import sys
from pathlib import Path
import h5py, numpy as np
SKIP = {"compile_seconds", "kernel_seconds", "wall_seconds", "thread_switches", "crushsim_version", "sample_path"}
def same(a, b):
    try:
        a, b = np.asarray(a), np.asarray(b)
        if a.dtype.kind == "f" or b.dtype.kind == "f":
            return a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
        return a.shape == b.shape and np.array_equal(a, b)
    except Exception:
        return a == b
def walk(f):
    out = {}
    def visit(name, obj):
        for k, v in obj.attrs.items():
            out[f"{name}@{k}"] = v
        if isinstance(obj, h5py.Dataset):
            out[name] = obj[()]
    for k, v in f.attrs.items():
        out[f"@{k}"] = v
    f.visititems(visit)
    return out
A, B = Path(sys.argv[1]), Path(sys.argv[2])
for fa in sorted(A.glob("*.h5")):
    fb = B / fa.name
    with h5py.File(fa) as x, h5py.File(fb) as y:
        wa, wb = walk(x), walk(y)
    diff = [k for k in sorted(set(wa) | set(wb)) if k.split("@")[-1] not in SKIP
            and (k not in wa or k not in wb or not same(wa[k], wb[k]))]
    print(f"{fa.name}: {len(wa)} entries, {'the same' if not diff else 'DIFFERENT: ' + ', '.join(diff[:12])}")
