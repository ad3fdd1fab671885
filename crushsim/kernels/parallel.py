"""The contact and update passes split over numba's threads, without races.

Contiguous blocks of disks (balanced by cost for the contacts); each thread writes only its own
block and a halo buffer for partners beyond it, so there is no shared force array; in the update
pass each block first adds the halo terms that fall on its disks, in the order of the blocks, so
the sums do not depend on how many threads ran the blocks. ``blocked_*`` run the same blocks on
the calling thread alone (the same results, without the threading layer);
``serial_contact_forces`` is the one-block pass the step loop uses below ``PARALLEL_MIN_DISKS``.
``parallel_step`` runs both passes of a step in one parallel region, the threads meeting between
them at a barrier of their own (``kernels.atomics``).
"""

import numpy as np
from numba import prange

from crushsim.kernels import layout as L
from crushsim.kernels._jit import jit, jit_parallel
from crushsim.kernels.atomics import LINE, claim, count_up, read, yield_cpu
from crushsim.kernels.forces import add_wall_forces, pair_forces, wall_contacts
from crushsim.kernels.motion import integrate


@jit
def balance(n, chunks, rowptr, coord, bounds):
    """Row blocks of about equal cost for the parallel contact pass: a row costs its pairs plus
    three more for each force-carrying contact of its disk at the last step (a pair in contact
    costs several times one that is not)."""
    total = 0.0
    for i in range(n):
        total += (rowptr[i + 1] - rowptr[i]) + 3.0 * coord[i]
    bounds[0] = 0
    c = 1
    acc = 0.0
    for i in range(n):
        acc += (rowptr[i + 1] - rowptr[i]) + 3.0 * coord[i]
        while c < chunks and acc >= c * total / chunks:
            bounds[c] = i + 1
            c += 1
    while c <= chunks:
        bounds[c] = n
        c += 1


@jit
def halo_widths(chunks, bounds, rowptr, col, width):
    """``width[c]``: how many disks past block c's last one its pairs reach (its halo, the
    partners j >= hi its pass writes into its own buffers). It changes only with the list and
    the blocks, so it is found where they change (``split_blocks``), not every step."""
    for c in range(chunks):
        lo = bounds[c]
        hi = bounds[c + 1]
        top = hi
        for k in range(rowptr[lo], rowptr[hi]):
            top = max(top, col[k] + 1)
        width[c] = top - hi


@jit
def wall_blocks(chunks, bounds, n_wp, wp_disk, wbounds):
    """``wbounds[c]``: the first disk-wall contact of block c's disks (the list is sorted by
    disk), so that a block's disks and their wall contacts go to the same thread."""
    k = 0
    for c in range(chunks):
        while k < n_wp and wp_disk[k] < bounds[c]:
            k += 1
        wbounds[c] = k
    wbounds[chunks] = n_wp


@jit
def split_blocks(n, chunks, p, coord, bounds, width, wbounds):
    """The blocks of the parallel passes (``balance``), their halos (``halo_widths``) and
    their wall contacts (``wall_blocks``)."""
    balance(n, chunks, p.rowptr, coord, bounds)
    halo_widths(chunks, bounds, p.rowptr, p.col, width)
    wall_blocks(chunks, bounds, p.wp_count[0], p.wp_disk, wbounds)


@jit
def block_buffers(chunks, size):
    """The passes' buffers of ``chunks`` blocks (``bufs``): each block's halo force, torque,
    contact count and largest force, ``size`` disks wide, its energy and sample accumulators of
    the contact pass, then those of the update pass."""
    return (np.zeros((chunks, size, 2)), np.zeros((chunks, size)),
            np.zeros((chunks, size), np.int64), np.zeros((chunks, size)),
            np.zeros((chunks, L.N_ENERGY)), np.zeros((chunks, L.N_SAMPLE)),
            np.zeros((chunks, L.N_ENERGY)), np.zeros((chunks, L.N_SAMPLE)))


@jit
def _clear(lo, hi, d, iparams):
    """Zero what the contact pass accumulates for disks lo..hi-1: forces, moments and contact
    counts; the largest normal forces where ``iparams[CLEAR_PMAX]`` (a step that tracks them
    and the step after it: nothing writes them between), every wall-contact count where
    ``iparams[CLEAR_WCOORD]`` (else ``wall_contacts`` zeroes those of its listed disks, the
    only ones a step can count). Elsewhere each is zero already, and the two arrays are a third
    of the bytes the pass would zero."""
    d.force[lo:hi] = 0.0
    d.torque[lo:hi] = 0.0
    d.coord[lo:hi] = 0
    if iparams[L.CLEAR_WCOORD] == 1:
        d.wcoord[lo:hi] = 0
    if iparams[L.CLEAR_PMAX] == 1:
        d.pmax[lo:hi] = 0.0


@jit
def serial_contact_forces(n, d, p, energy, sample, params, iparams, last, track, scratch):
    _clear(np.int64(0), n, d, iparams)
    halo = (d.force, d.torque, d.coord, d.pmax)  # never written: every j < split = n
    tiles, rows, pairs, row_of = scratch
    return pair_forces(np.int64(0), n, n, d, p, halo, (tiles[0], rows[0], pairs[0], row_of),
                       energy, sample, params, iparams, last, track)


@jit
def _chunk_forces(c, bounds, d, w, p, bufs, scratch, width, wbounds, wout, params, iparams, last,
                  track):
    """Chunk c of the parallel contact pass: zero its block and its halo (``width[c]`` disks
    past it), then its pairs, then its disks' wall contacts (``wall_contacts``). Returns the
    pass's -1 or bad disk for the pairs and for the wall contacts."""
    fbuf, tbuf, cbuf, pbuf, abuf, sbuf = bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5]
    lo = bounds[c]
    hi = bounds[c + 1]
    _clear(lo, hi, d, iparams)
    fbuf[c, : width[c]] = 0.0
    tbuf[c, : width[c]] = 0.0
    cbuf[c, : width[c]] = 0
    pbuf[c, : width[c]] = 0.0
    abuf[c] = 0.0
    sbuf[c] = 0.0
    tiles, rows, pairs, row_of = scratch
    bad = pair_forces(lo, hi, hi, d, p, (fbuf[c], tbuf[c], cbuf[c], pbuf[c]),
                      (tiles[c], rows[c], pairs[c], row_of), abuf[c], sbuf[c], params, iparams,
                      last, track)
    return bad, wall_contacts(wbounds[c], wbounds[c + 1], d, w, p, wout, params, iparams, track)


@jit_parallel
def parallel_contact_forces(n, chunks, bounds, width, wbounds, d, w, p, wout, energy, sample,
                            params, iparams, last, track, bufs, scratch):
    """``pair_forces`` on ``chunks`` threads without races. Chunk c takes the contiguous block
    of CSR rows [lo, hi) holding about 1/chunks of the pairs; it alone writes the global arrays
    of disks lo..hi-1 (it zeroes them first), and its partners j >= hi go to its own halo
    buffers (``bufs``: force, torque, coord, pmax, energy and sample buffers of the contact
    pass, then the energy and sample buffers of the update pass; first axis the chunk, the halo
    ones ``width[c]`` disks wide: ``split_blocks``). The halos go onto their disks in the
    update pass's blocks (``halos_into``) or, where the forces are read before it, by
    ``add_halos``; the energy and sample buffers are added in here. As rows hold j > i, no
    chunk ever writes below its own block. With the disks sorted spatially the halos span a
    few hundred disks. Same results as the serial pass within round-off (sums grouped by
    chunk). Each chunk then takes its disks' wall contacts, whose rows of ``wout`` the step
    adds in in list order (``wall_sums``, and ``add_wall_forces`` in the update pass), so the
    wall contacts touch no disk of another thread's blocks. Returns the bad disk of the pairs
    (-1: none) and the first of the wall contacts. The parallel loop only calls
    ``_chunk_forces``: numba's parfor pass rewrites array statements in its body, and through
    a named tuple's fields it got a slice assignment wrong."""
    bad = np.full(chunks, -1, np.int64)
    wbad = np.full(chunks, -1, np.int64)
    for c in prange(chunks):
        bad[c], wbad[c] = _chunk_forces(np.int64(c), bounds, d, w, p, bufs, scratch, width,
                                        wbounds, wout, params, iparams, last,
                                        track)  # the blocked pass's int64: one compile
    add_block_sums(chunks, bufs, energy, sample)
    return bad.max(), _first_bad(wbad)


@jit
def blocked_contact_forces(n, chunks, bounds, width, wbounds, d, w, p, wout, energy, sample,
                           params, iparams, last, track, bufs, scratch):
    """``parallel_contact_forces`` on the calling thread alone: the same blocks and the same
    sums, so the same results bit for bit, without the threading layer's cost."""
    bad = -1
    wbad = np.full(chunks, -1, np.int64)
    for c in range(chunks):
        b, wbad[c] = _chunk_forces(c, bounds, d, w, p, bufs, scratch, width, wbounds, wout,
                                   params, iparams, last, track)
        bad = max(bad, b)
    add_block_sums(chunks, bufs, energy, sample)
    return bad, _first_bad(wbad)


@jit
def _first_bad(wbad):
    """The wall contacts' bad disk of the lowest block that has one (the first in list order,
    as one pass over the contacts stops at it); -1: none."""
    for c in range(wbad.shape[0]):
        if wbad[c] >= 0:
            return wbad[c]
    return -1


@jit
def add_block_sums(chunks, bufs, energy, sample):
    """Add each block's energy and sample accumulators of the contact pass in, block by block."""
    _add_sums(chunks, energy, sample, bufs[4], bufs[5])


@jit
def add_update_sums(chunks, bufs, energy, sample):
    """The same for the update pass's accumulators."""
    _add_sums(chunks, energy, sample, bufs[6], bufs[7])


@jit
def add_halos(chunks, bounds, width, d, bufs):
    """Add every block's halo buffers in, on the calling thread: each disk's halo terms in the
    order of the blocks, as ``halos_into`` adds them block by block in the update pass. For the
    steps whose forces are read before that pass (``step.advance``)."""
    for k in range(1, chunks):
        halos_into(k, bounds, width, d, bufs)


@jit
def halos_into(k, bounds, width, d, bufs):
    """Add what the blocks below block k left in their halo buffers onto block k's disks: for
    each disk, block 0's term first, then block 1's, and so on, the order of a pass over the
    blocks one after another (the blocks' loop outside, the disks' inside gives each disk its
    terms in that order), so the sums do not depend on which thread adds them."""
    fbuf, tbuf, cbuf, pbuf = bufs[0], bufs[1], bufs[2], bufs[3]
    force, torque, coord, pmax = d.force, d.torque, d.coord, d.pmax
    lo = bounds[k]
    hi = bounds[k + 1]
    for c in range(k):
        top = bounds[c + 1]  # block c's halo: disks top .. top + width[c] - 1
        for j in range(max(lo, top), min(hi, top + width[c])):
            h = j - top
            force[j, 0] += fbuf[c, h, 0]
            force[j, 1] += fbuf[c, h, 1]
            torque[j] += tbuf[c, h]
            coord[j] += cbuf[c, h]
            pmax[j] = max(pmax[j], pbuf[c, h])


@jit_parallel
def parallel_integrate(n, chunks, bounds, width, wbounds, d, p, wout, params, iparams, energy,
                       sample, last, halos, bufs, utiles):
    """``integrate`` on ``chunks`` threads, each over a block of disks with its own energy and
    sample accumulators (``bufs[6]``, ``bufs[7]``), summed afterwards block by block, and its
    own tile (``utiles[c]``). The blocks are the contact pass's (``bounds``), so the thread that
    summed a disk's forces moves it, and the forces stay in that core's cache. Each block first
    adds, where ``halos``, the halo terms the blocks below it left for its disks
    (``halos_into``; where the forces are read between the passes, ``step.advance`` has added
    them already), then its disks' wall contacts (``add_wall_forces``, in list order: after the
    pairs and the halos, as a pass over the walls after the contact pass would)."""
    bad = np.full(chunks, -1, np.int64)
    moved2 = np.zeros(chunks)
    for c in prange(chunks):
        bad[c], moved2[c] = _update_block(np.int64(c), bounds, width, wbounds, d, p, wout,
                                          params, iparams, last, halos, bufs, utiles)
    add_update_sums(chunks, bufs, energy, sample)
    return bad.max(), moved2.max()


@jit
def blocked_integrate(n, chunks, bounds, width, wbounds, d, p, wout, params, iparams, energy,
                      sample, last, halos, bufs, utiles):
    """``parallel_integrate`` on the calling thread alone: the same blocks and sums."""
    bad, moved2 = -1, 0.0
    for c in range(chunks):
        b, m = _update_block(c, bounds, width, wbounds, d, p, wout, params, iparams, last,
                             halos, bufs, utiles)
        bad, moved2 = max(bad, b), max(moved2, m)
    add_update_sums(chunks, bufs, energy, sample)
    return bad, moved2


@jit
def _update_block(c, bounds, width, wbounds, d, p, wout, params, iparams, last, halos, bufs,
                  utiles):
    """Block c of the update pass: its halo terms (where ``halos``), its wall contacts' forces,
    then ``integrate`` over its disks into its accumulators."""
    abuf, sbuf = bufs[6], bufs[7]
    abuf[c] = 0.0
    sbuf[c] = 0.0
    if halos:
        halos_into(c, bounds, width, d, bufs)
    add_wall_forces(wbounds[c], wbounds[c + 1], p, wout, d.force, d.torque)
    return integrate(bounds[c], bounds[c + 1], d, params, iparams, abuf[c], sbuf[c], last,
                     utiles[c])


#: reads of the barrier's count between yields of the processor
SPINS = 1 << 16


@jit_parallel
def parallel_step(n, chunks, bounds, width, wbounds, d, w, p, wout, params, iparams, last, track,
                  bufs, scratch, utiles, flags):
    """The contact pass and the update pass of a step in one parallel region. Iteration c of
    its loop takes block c of the contact pass (``_chunk_forces``) and then any other block
    still unclaimed; the threads meet once every block is done; then the same for the update
    pass (``_update_block``, halos and wall forces first), unless a block found an overlap too
    large (the update is then left undone, as the two regions of ``parallel_contact_forces``
    and ``parallel_integrate`` leave it). The same blocks and sums as those two, so the same
    results bit for bit, but one region a step instead of two: for the steps whose forces
    nothing reads between the passes (no ``track``: no check, not a call's last step), with
    the walls' sums, servo and work of the step taken after the region (they move no disk).
    ``flags``: the claims and the barrier's count, a cache line each (``(2 chunks + 1) LINE``
    slots, ``kernels.atomics``).

    numba's static schedule gives each thread a run of iterations, so a thread takes its own
    blocks first, and one that a busy host slows is helped by the others with the blocks it
    has not reached; claims are compare-and-swap, so each block runs once. A thread waits at
    the barrier only for blocks already claimed, which running threads will finish, so the
    region cannot deadlock however its iterations are spread over threads (interpreted, one
    after another, the first does every block). The contact pass's energy and sample buffers
    are added in by the caller (``add_block_sums``), then the walls', then the update pass's
    (``add_update_sums``), in the order of the two-region step. Returns (the bad disk of the
    pairs, of the wall contacts, of the update, each -1 for none; the largest squared
    move)."""
    bad = np.full(chunks, -1, np.int64)
    wbad = np.full(chunks, -1, np.int64)
    ubad = np.full(chunks, -1, np.int64)
    moved2 = np.zeros(chunks)
    flags[:] = 0
    for c in prange(chunks):
        _step_share(np.int64(c), chunks, bounds, width, wbounds, d, w, p, wout, params, iparams,
                    last, track, bufs, scratch, utiles, flags, bad, wbad, ubad, moved2)
    return bad.max(), _first_bad(wbad), ubad.max(), moved2.max()


@jit
def _step_share(first, chunks, bounds, width, wbounds, d, w, p, wout, params, iparams, last,
                track, bufs, scratch, utiles, flags, bad, wbad, ubad, moved2):
    """Iteration ``first`` of ``parallel_step``'s loop: block ``first`` of the contact pass,
    then each other block still unclaimed (``first`` + 1, + 2, ... round the blocks), the
    barrier, then the same for the update pass."""
    done = 2 * chunks * LINE
    for k in range(chunks):
        c = (first + k) % chunks
        if claim(flags, c * LINE):
            bad[c], wbad[c] = _chunk_forces(c, bounds, d, w, p, bufs, scratch, width, wbounds,
                                            wout, params, iparams, last, track)
            count_up(flags, done)
    spins = 0
    while read(flags, done) < chunks:
        spins += 1
        if spins % SPINS == 0:
            yield_cpu()
    for c in range(chunks):
        if bad[c] >= 0 or wbad[c] >= 0:
            return
    for k in range(chunks):
        c = (first + k) % chunks
        if claim(flags, (chunks + c) * LINE):
            ubad[c], moved2[c] = _update_block(c, bounds, width, wbounds, d, p, wout, params,
                                               iparams, last, not track, bufs, utiles)


@jit
def _add_sums(chunks, energy, sample, abuf, sbuf):
    for c in range(chunks):
        energy += abuf[c]
        sample[: L.N_SAMPLE_OWN] += sbuf[c, : L.N_SAMPLE_OWN]
