"""A busy neighbour for ``beside_hog.py``: runs until killed on one core, either a vector loop
of square roots and divisions in 16 KB (``vector``) or a stream copying one array of N doubles
into another (``stream N``: 131072 is 2 MB in all, within the shared cache; 1048576 is 16 MB,
beyond it):

    python docs/scripts/speed/neighbour_hog.py vector | stream N
"""
import sys, numba, numpy as np, math
@numba.njit
def vec(x, y, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            y[i] = math.sqrt(x[i] + y[i]) / (y[i] + 1.5)
    return y[0]
@numba.njit
def stream(x, y, reps):
    for _ in range(reps):
        for i in range(x.shape[0]):
            y[i] = 1.0000001 * x[i]
    return y[0]
kind = sys.argv[1]
if kind == "vector":
    x = np.random.random(1024); y = np.ones(1024)
    while True: vec(x, y, 10000)
else:
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 1 << 18
    x = np.random.random(n); y = np.ones(n)
    while True: stream(x, y, 50)
