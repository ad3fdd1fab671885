"""The kernels' vocabulary: index constants, sub-model codes and the array bundles.

Plain module-level integers, so numba folds them as compile-time constants.

Arrays travel through the kernels as three bundles (named tuples, which numba compiles as
structs): ``DiskArrays``, ``WallArrays`` and ``PairArrays``, their fields named as the
``crushsim.state`` dataclasses name them. Each contact, disk-disk or disk-wall, keeps its history
in a row of ``hist`` / ``wp_hist`` whose columns are the ``H_*`` below; a scene allocates only
the columns its sub-models use (``hist_width``), and growing, permuting, deleting and carrying
the history over a rebuild copy whole rows, blind to what the columns hold.

``params`` (float64, length N_PARAMS): the run constants the step loop needs.
``energy`` (float64, length N_ENERGY): running integrals since the start of the run, J.
``sample`` (float64, length N_SAMPLE): instantaneous quantities at the last step of a call,
taken at integer time t (positions and forces of step t, velocities synchronised to t as
v(t) = v(t - dt/2) + a(t) dt / 2, as velocity Verlet does).
"""

from collections import namedtuple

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
MU_ROLL = 13  # rolling friction coefficient: |M_r| <= MU_ROLL * rolling radius * fn
K_ROLL = 14  # rolling stiffness k_r = K_ROLL * k_s * (rolling radius)^2
N_PARAMS = 15

# ``iparams`` (int64, length N_IPARAMS): breakage switches and the global step count
BREAK_ON = 0  # 1 when the scenario has a [breakage] table
MAX_COORD = 1  # only disks with at most this many force-carrying contacts may break
COUNT_WALLS = 2  # 1: wall contacts count in that coordination number
CHECK_EVERY = 3  # steps between breakage checks
FRAGMENT_DELAY = 4  # steps a fragment must exist before it may break
STEP0 = 5  # global step number of the first step of this call
REBUILDS = 6  # neighbour-list builds so far (the kernel counts its own)
BLOCKS = 7  # 1: serial passes; k > 1: contact and update passes in k blocks, on numba's threads
SERVO_ON = 8  # 1 when some wall body is servo-controlled
DRIVEN = 9  # row of the driven disk (the wheel), -1: none
CYCLIC_ON = 10  # 1 when some wall body is under cyclic loading
BONDS_LOST = 11  # bonded pairs that moved apart by more than the skin (the bond is lost)
DAMPING_MODEL = 12  # contact damping sub-model: DAMPING_NONE or DAMPING_VISCOUS
ROLLING_MODEL = 13  # rolling resistance sub-model: ROLLING_NONE or ROLLING_SPRING
BONDS_MODEL = 14  # bond sub-model: BONDS_NONE or BONDS_CONTACT
THREADED = 15  # 1: the blocks run on numba's threads; 0: on the calling thread (same results)
# a trial of the other thread setting within a call (``step.advance``, crushsim.threads)
TRIAL_STEPS = 16  # steps timed in each of the trial's two windows, twice as long (0: none)
CLOCK = 17  # the clock the trial is timed by (time.CLOCK_MONOTONIC: its number is the system's)
TRIAL_NS_ONE = 18  # out: ns of the timed steps on the calling thread alone (-1: the call ended first)
TRIAL_NS_MANY = 19  # out: the same on numba's threads (-1: the same; cut short: scaled to as many)
TRIAL_BACK = 20  # out: the step of the call at which its watch went back (-1: it did not)
TRIAL_NS_WATCH = 21  # out: ns of the watched windows that sent it back, per window (-1: none)
# what a step's contact pass zeroes besides the forces, moments and contact counts, set by the
# step loop (``step.advance``) step by step: 1 or 0
CLEAR_PMAX = 22  # the largest normal forces: where the step tracks them, and the step after
CLEAR_WCOORD = 23  # every disk's wall-contact count, where the wall list is new to the call
N_IPARAMS = 24

# what a disk-wall contact adds to its disk, its wall, the losses and the sample: a row of the
# wall pass's output per contact (``forces.wall_contacts``), added in in list order; the columns
# the walls and losses read every step come first (64 bytes)
WO_TOUCH = 0  # 1.0: the contact carries a force; 0.0: open (its lost spring energy only)
WO_FX = 1  # force on the disk, N
WO_FY = 2
WO_KN = 3  # its normal stiffness (for the servo's body stiffness)
WO_FRICTION = 4  # friction loss, J (of an open contact: its shear spring's energy)
WO_VISCOUS = 5  # dashpot loss, J
WO_ROLLING = 6  # rolling loss, J (of an open contact: its rolling spring's energy)
WO_TORQUE = 7  # moment on the disk, N m
WO_FN_EL = 8  # for the sample: elastic and total normal force, shear force, N
WO_FN = 9
WO_FS = 10
WO_KS = 11  # shear and rolling stiffness
WO_M_ROLL = 12  # rolling moment, N m
WO_K_ROLL = 13
N_WALL_OUT = 16  # 128 bytes a row (padded)

# the trial's own state within a call (``step._trial_turn``, an int64 array of N_TRIAL_STATE)
T_PHASE = 0  # T_ONE, T_MANY, T_WATCH or T_OVER
T_MARK = 1  # the clock at the start of the part being timed, ns
T_START = 2  # the clock at the start of the window on numba's threads, ns
T_DROPPED = 3  # ns of the timed steps of the setting the trial dropped
T_SLOW = 4  # watched windows in a row slower than that
T_SLOW_NS = 5  # their ns
N_TRIAL_STATE = 6
T_ONE, T_MANY, T_WATCH, T_OVER = 0, 1, 2, 3

# sub-model codes, one dispatcher each in kernels.forces (the normal law is always linear and
# the tangential law always Coulomb: they have no code yet)
DAMPING_NONE = 0
DAMPING_VISCOUS = 1  # a normal dashpot of BETA_N times critical damping
ROLLING_NONE = 0
ROLLING_SPRING = 1  # an elastic-plastic rolling spring (Iwashita & Oda 1998), K_ROLL and MU_ROLL
BONDS_NONE = 0
BONDS_CONTACT = 1  # contact bonds (tension, no slip) where hist[k, H_BN] > 0
#: the names a scenario file uses for each sub-model ([contact] <mode> = "<name>") and their codes
MODELS = {
    "normal": {"linear": 0},
    "tangential": {"coulomb": 0},
    "damping": {"none": DAMPING_NONE, "viscous": DAMPING_VISCOUS},
    "rolling": {"none": ROLLING_NONE, "spring": ROLLING_SPRING},
    "bonds": {"none": BONDS_NONE, "contact": BONDS_CONTACT},
}
#: where the code of each sub-model the scenario chooses goes in ``iparams`` (the bond code says
#: whether the scene has bonds yet: it is set when a study makes them)
MODEL_INDEX = {"damping": DAMPING_MODEL, "rolling": ROLLING_MODEL}
#: the [contact] constants of the sub-models and their place in ``params``
MODEL_PARAMS = {"rolling_friction": MU_ROLL, "rolling_stiffness": K_ROLL}

# per-contact history, columns of ``hist`` (disk-disk) and ``wp_hist`` (disk-wall)
H_FS = 0  # shear force along the tangent, N
H_FN = 1  # elastic normal force, N (negative: a bond in tension)
H_MR = 2  # rolling moment on the first body, N m (ROLLING_SPRING)
H_BN = 3  # bond normal (tensile) strength, N; 0: unbonded (BONDS_CONTACT)
H_BS = 4  # bond shear strength, N
N_HIST = 5
#: (iparams index, code, the last history column that sub-model needs)
MODEL_COLUMNS = ((ROLLING_MODEL, ROLLING_SPRING, H_MR), (BONDS_MODEL, BONDS_CONTACT, H_BS))


def hist_width(iparams) -> int:
    """History columns the sub-models of ``iparams`` need (the others are left out)."""
    return 1 + max([H_FN] + [col for index, code, col in MODEL_COLUMNS if iparams[index] == code])


# per-pair materials (derived at each rebuild from the two disks), columns of ``mat``
M_KN = 0  # normal stiffness of the pair, the disks' springs in series, N/m
M_KS = 1  # shear stiffness, N/m
M_MU = 2  # friction coefficient, the smaller of the two
N_MAT = 3

# energy accumulators
W_BOUNDARY = 0  # work done on the disks by moving walls
W_GRAVITY = 1  # work done by gravity
D_FRICTION = 2  # dissipated in contact slip
D_DAMPING = 3  # dissipated by local damping
D_VISCOUS = 4  # dissipated by viscous contact dashpots
D_BONDS = 5  # released by contact bonds as they broke
D_ROLLING = 6  # dissipated in rolling slip (ROLLING_SPRING)
N_ENERGY = 7
#: the dissipation integrals as history columns, in budget order: (column, index in
#: ``energy``, the sub-model it belongs to as (iparams index, code), or None: always there)
DISSIPATION = (("d_friction", D_FRICTION, None), ("d_damping", D_DAMPING, None),
               ("d_viscous", D_VISCOUS, None), ("d_bonds", D_BONDS, None),
               ("d_rolling", D_ROLLING, (ROLLING_MODEL, ROLLING_SPRING)))

# instantaneous sample
E_KIN_TRANS = 0
E_KIN_ROT = 1
E_STRAIN_N = 2
E_STRAIN_S = 3
SUM_UNBALANCED = 4  # sum over disks of |contact force + weight|, N
SUM_CONTACT = 5  # sum over contacts of |contact force|, N
N_CONTACTS = 6  # contacts carrying force (disk-disk + disk-wall)
E_STRAIN_R = 7  # energy in the rolling springs (ROLLING_SPRING)
N_SAMPLE_OWN = 8
STRAIN = (E_STRAIN_N, E_STRAIN_S, E_STRAIN_R)  # the springs' energies, summed in this order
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


# --- the array bundles -------------------------------------------------------------------------
#: per-disk arrays (capacity rows; the live count n travels beside the bundle)
DiskArrays = namedtuple("DiskArrays", (
    "pos", "vel", "spin", "force", "torque", "radius", "mass", "inertial_mass", "inertia",
    "kn", "ks", "mu", "coord", "wcoord", "pmax", "pdir", "strength", "born", "util", "pos_ref"))
#: wall segments and their rigid bodies
WallArrays = namedtuple("WallArrays", (
    "seg", "kn", "ks", "mu", "body", "force", "vel", "disp", "disp_ref", "servo_axis",
    "servo_force", "servo_vmax", "cycle"))
#: the CSR disk-disk pair list and the disk-wall pair list, with their histories
PairArrays = namedtuple("PairArrays", (
    "rowptr", "col", "hist", "mat", "wp_count", "wp_disk", "wp_wall", "wp_hist"))
