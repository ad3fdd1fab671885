"""Index constants for the small parameter, accumulator and sample arrays the kernels share.

Plain module-level integers, so numba folds them as compile-time constants.

``params`` (float64, length N_PARAMS): the run constants the step loop needs.
``energy`` (float64, length N_ENERGY): running integrals since the start of the run, J.
``sample`` (float64, length N_SAMPLE): instantaneous quantities at the last step of a call,
taken at integer time t (positions and forces of step t, velocities synchronised to t as
v(t) = v(t - dt/2) + a(t) dt / 2, as velocity Verlet does).
"""

# params
DT = 0
GX = 1
GY = 2
ALPHA = 3  # local damping coefficient (0 = off)
BETA_N = 4  # viscous normal damping, fraction of critical (0 = off)
SKIN = 5  # neighbour-list skin, m
MAX_OVERLAP = 6  # overlap / smaller radius that stops the run as unstable
MIN_BREAK_RADIUS = 7  # comminution limit: smaller disks do not break, m
SERVO_GAIN = 8  # servo gain (PFC style, about 0.8)
PERIOD = 9  # period of the x axis, m (0: not periodic)
DRIVEN_FX = 10  # force applied to the driven disk (the wheel), N
DRIVEN_FY = 11
DRIVEN_VX = 12  # prescribed x velocity of the driven disk, m/s (NaN: free)
N_PARAMS = 13

# ``iparams`` (int64, length N_IPARAMS): breakage switches and the global step count
BREAK_ON = 0  # 1 when the scenario has a [breakage] table
MAX_COORD = 1  # only disks with at most this many force-carrying contacts may break
COUNT_WALLS = 2  # 1: wall contacts count in that coordination number
CHECK_EVERY = 3  # steps between breakage checks
FRAGMENT_DELAY = 4  # steps a fragment must exist before it may break
STEP0 = 5  # global step number of the first step of this call
REBUILDS = 6  # neighbour-list builds so far (the kernel counts its own)
THREADS = 7  # 1: serial; k > 1: contact and update passes in k chunks on numba's threads
SERVO_ON = 8  # 1 when some wall body is servo-controlled
DRIVEN = 9  # row of the driven disk (the wheel), -1: none
CYCLIC_ON = 10  # 1 when some wall body is under cyclic loading
BONDS_LOST = 11  # bonded pairs that moved apart by more than the skin (the bond is lost)
N_IPARAMS = 12

# energy accumulators
W_BOUNDARY = 0  # work done on the disks by moving walls
W_GRAVITY = 1  # work done by gravity
D_FRICTION = 2  # dissipated in contact slip
D_DAMPING = 3  # dissipated by local damping
D_VISCOUS = 4  # dissipated by viscous contact dashpots
D_BONDS = 5  # released by contact bonds as they broke
N_ENERGY = 6

# instantaneous sample
E_KIN_TRANS = 0
E_KIN_ROT = 1
E_STRAIN_N = 2
E_STRAIN_S = 3
SUM_UNBALANCED = 4  # sum over disks of |contact force + weight|, N
SUM_CONTACT = 5  # sum over contacts of |contact force|, N
N_CONTACTS = 6  # contacts carrying force (disk-disk + disk-wall)
N_SAMPLE_OWN = 7
# followed by a copy of the energy integrals up to time t, at the same offsets as in ``energy``
N_SAMPLE = N_SAMPLE_OWN + N_ENERGY

# return codes of advance()
DONE = 0  # all requested steps taken
GROW_PAIRS = 1  # the pair list needs more capacity than it has: grow it in Python, call again
GROW_WALL_PAIRS = 2
UNSTABLE_NAN = 3  # a velocity became NaN or infinite, or would move a disk over half the skin
UNSTABLE_OVERLAP = 4  # an overlap exceeded MAX_OVERLAP of the smaller radius
BREAK = 5  # at least one disk meets the breakage criterion (``util`` > 1): break it in Python
TURN = 6  # a cyclically loaded body reversed (the step is complete): Python records the turn
