"""The step budget of a loading stage: one rule for every protocol."""

#: a loading stage may take this many times the steps of its travel at the initial timestep:
#: breaks shrink dt (the crushed bed's smallest fragments), and the stage's own stop condition
#: (a force, a displacement) ends it much sooner
DT_ROOM = 50


def travel_steps(distance: float, speed: float, dt0: float) -> int:
    """The most steps a stage may take to move a body ``distance`` (m) at ``speed`` (m/s) with
    the initial timestep ``dt0`` (s): the travel's steps times ``DT_ROOM``, plus one."""
    return int(distance / (speed * dt0)) * DT_ROOM + 1
