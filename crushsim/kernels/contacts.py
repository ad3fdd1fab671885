"""Linear spring contact laws as small scalar functions (Cundall & Strack 1979; PFC2D manual).

Sign convention, used by every kernel: for a contact between body i and body j, the unit
normal ``n_ij`` points from i to j and the tangent is ``t_ij = (-n_y, n_x)`` (n rotated by
+90 deg). ``overlap > 0`` means the bodies interpenetrate. ``fn`` is the compressive normal
force magnitude (N): the force on i is ``-fn * n_ij + fs * t_ij``, the force on j its opposite.
``vn`` is the approach speed ``(v_i - v_j) . n_ij`` and ``vt`` the tangential speed of i's
contact point relative to j's, ``(v_ci - v_cj) . t_ij`` (m/s).

In 2D the shear force is kept as its scalar component ``fs`` along ``t_ij``; the stored force
vector therefore turns with the contact normal exactly, which is the rotation step of the
incremental shear law in 3D codes.
"""

import math

import numba

from crushsim.kernels._jit import jit


@jit
def series(k_a, k_b):
    """Stiffness of two springs in series, k = k_a k_b / (k_a + k_b) (N/m); 0 if both are 0."""
    total = k_a + k_b
    return k_a * k_b / total if total > 0.0 else 0.0


#: ``series`` lifted over arrays (the stiffness of each disk against the stiffest body)
series_of = numba.vectorize(["float64(float64, float64)"], cache=True)(
    getattr(series, "py_func", series))  # (the plain function with NUMBA_DISABLE_JIT)


@jit
def normal_force(kn, overlap):
    """Elastic normal force of the linear spring, fn = kn * overlap (N). No tension."""
    return kn * overlap if overlap > 0.0 else 0.0


@jit
def dashpot_coefficient(beta, m_eff, kn):
    """Viscous normal dashpot c = 2 beta sqrt(m_eff kn) (N s/m), beta the fraction of critical."""
    return 2.0 * beta * math.sqrt(m_eff * kn)


@jit
def coulomb_cap(fs_trial, mu, fn):
    """Slip model: |fs| <= mu fn; the trial force is scaled back onto the cone when it exceeds it."""
    limit = mu * fn
    if fs_trial > limit:
        return limit
    if fs_trial < -limit:
        return -limit
    return fs_trial


@jit
def shear_force(fs_old, ks, vt, dt, mu, fn):
    """Incremental shear force: fs = cap(fs_old - ks vt dt), and the energy lost to slip (J).

    The loss is the work put into the tangential spring over the step, -(fs_old + fs)/2 * du
    (trapezoidal rule, du = vt dt), less the change of its stored energy (fs^2 - fs_old^2)/(2 ks):
    zero while the contact sticks, positive when it slips or when a falling fn lowers the cap.
    """
    du = vt * dt
    trial = fs_old - ks * du
    fs = coulomb_cap(trial, mu, fn)
    if fs == trial:  # the contact sticks: all the work went into the spring
        return fs, 0.0
    loss = -0.5 * (fs_old + fs) * du
    if ks > 0.0:
        loss -= (fs * fs - fs_old * fs_old) / (2.0 * ks)
    return fs, loss


@jit
def spring_energy(f, k):
    """Energy stored in a linear spring carrying force f, f^2 / (2 k) (J); 0 for k = 0."""
    return 0.5 * f * f / k if k > 0.0 else 0.0


@jit
def contact_response(overlap, vn, vt, fs_old, k_n, k_s, mu, beta_n, m_eff, dt):
    """The whole contact law for one step: (fn_el, fn, fs, friction loss, dashpot loss).

    fn_el = kn overlap is the spring (the energy it stores is fn_el^2 / (2 kn)); fn adds the
    dashpot c vn when beta_n > 0 (it acts while the bodies overlap, so restitution is
    exp(-pi beta / sqrt(1 - beta^2))); fs is the capped incremental shear force. Losses in J.
    """
    fn_el = normal_force(k_n, overlap)
    fn = fn_el
    viscous = 0.0
    if beta_n > 0.0:
        c_n = dashpot_coefficient(beta_n, m_eff, k_n)
        fn += c_n * vn
        viscous = c_n * vn * vn * dt
    fs, friction = shear_force(fs_old, k_s, vt, dt, mu, fn_el)
    return fn_el, fn, fs, friction, viscous


@jit
def bond_response(overlap, vt, fs_old, k_n, k_s, dt):
    """A contact bond (PFC's contact bond): the normal spring works in tension too and the
    shear spring never slips: (fn_el = kn overlap, negative in tension; fs = fs_old - ks vt dt)."""
    return k_n * overlap, fs_old - k_s * vt * dt


@jit
def break_bond(fn_el, fs, k_n, k_s, mu):
    """The forces of a bond that just broke, now an ordinary frictional contact: no tension,
    the shear force capped by the slip model. Returns (fn_el, fs, energy released, J)."""
    fn_new = max(fn_el, 0.0)
    fs_new = coulomb_cap(fs, mu, fn_new)
    released = (spring_energy(fn_el, k_n) - spring_energy(fn_new, k_n)
                + spring_energy(fs, k_s) - spring_energy(fs_new, k_s))
    return fn_new, fs_new, released


@jit
def rolling_radius(r_i, r_j):
    """Rolling radius of a contact, r_i r_j / (r_i + r_j) (m); r_j = inf for a flat wall gives r_i."""
    return r_i if math.isinf(r_j) else r_i * r_j / (r_i + r_j)


@jit
def rolling_moment(m_old, k_r, w_rel, dt, mu_r, r_roll, fn):
    """Elastic-plastic rolling resistance (Iwashita & Oda 1998; Ai et al. 2011, type A without
    its damper): the moment on the first body, m = cap(m_old - k_r w_rel dt) with
    |m| <= mu_r r_roll fn, w_rel = w_i - w_j the relative rolling rate (rad/s); returns (m, the
    energy lost to rolling slip, J). The same incremental law as the shear force, with the
    relative rotation in place of the tangential displacement and mu_r r_roll as the friction
    coefficient, so the loss is booked the same way and the energy budget closes."""
    return shear_force(m_old, k_r, w_rel, dt, mu_r * r_roll, fn)
