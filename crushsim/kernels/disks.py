"""The laws of one disk, one home for the kernels and the Python layers alike: its mass, and
the Brazilian-test breakage rule (Lobo-Guerrero & Vallejo 2005).

A disk of radius r is a cylinder of length ``THICKNESS`` (as in PFC2D); under a diametral
load P its tensile stress is sigma_t = 2 P / (pi D L), D = 2 r; it may break when at most
``max_coordination`` force-carrying contacts hold it (walls counted or not). The functions take
scalars (the kernels, the event log) or arrays (the construction stages' stop checks).
"""

import math

import numpy as np

from crushsim.kernels._jit import jit

THICKNESS = 1.0  # m, out-of-plane length L of every disk (as in PFC2D)


def disk_mass(density, r):
    """Mass of disks of radius ``r`` (m) and ``density`` (kg/m^3): rho pi r^2 L (kg)."""
    return density * np.pi * np.asarray(r) ** 2 * THICKNESS


@jit
def tensile_stress(P, r):
    """Brazilian tensile stress sigma_t = 2 P / (pi D L) (Pa) of a disk of radius ``r`` (m)
    under its largest normal contact force ``P`` (N)."""
    return 2.0 * P / (math.pi * 2.0 * r * THICKNESS)


@jit
def break_force(sigma, r):
    """The load P at which ``tensile_stress(P, r)`` reaches the strength ``sigma``: pi r L sigma."""
    return math.pi * r * THICKNESS * sigma


@jit
def counted_contacts(coord, wcoord, count_walls):
    """The contacts the coordination rule counts: all (``count_walls``) or the disks' only."""
    return coord if count_walls else coord - wcoord
