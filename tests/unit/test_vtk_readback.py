"""The ParaView sidecar (crushsim.output.xdmf) read back by VTK's own XDMF reader, the one
ParaView's "XDMF Reader" is: per snapshot the disks as points with their arrays, the loaded
contacts as lines with their forces, the walls as lines. The run is the session's tiny
crushable twin (conftest.py), whose run wrote the sidecar beside its file."""

import h5py
import numpy as np
import pytest
import vtk
from vtkmodules.util.numpy_support import vtk_to_numpy

from crushsim.output.xdmf import write_xdmf
from crushsim.runfile import open_run

VTK_VERTEX, VTK_LINE = 1, 3  # vtkCellType; a Polyvertex of one point reads as a vertex (1) or
VTK_POLY_VERTEX, VTK_POLY_LINE = 2, 4  # a poly vertex (2), a two-point Polyline as a poly line


@pytest.fixture(scope="module")
def reader(tiny):
    path = tiny.crushable.with_suffix(".xdmf")
    assert path.is_file()
    r = vtk.vtkXdmfReader()
    r.SetFileName(str(path))
    r.UpdateInformation()
    return r


def times(reader) -> list[float]:
    info = reader.GetOutputInformation(0)
    return list(info.Get(vtk.vtkStreamingDemandDrivenPipeline.TIME_STEPS()))


def blocks(reader, t: float) -> dict:
    reader.UpdateTimeStep(t)
    out = reader.GetOutputDataObject(0)
    assert out.IsA("vtkMultiBlockDataSet")
    # the reader makes the grids' names unique over the file: "disks", then "disks[1]", ...
    return {out.GetMetaData(k).Get(vtk.vtkCompositeDataSet.NAME()).split("[")[0]:
            out.GetBlock(k) for k in range(out.GetNumberOfBlocks())}


def point_ids(grid, kind) -> np.ndarray:
    """The point ids of every cell of ``grid`` (cells of one size), checking their type."""
    rows = []
    for c in range(grid.GetNumberOfCells()):
        cell = grid.GetCell(c)
        assert cell.GetCellType() in kind
        rows.append([cell.GetPointId(i) for i in range(cell.GetNumberOfPoints())])
    return np.array(rows, dtype=np.int64).reshape(grid.GetNumberOfCells(), -1)


def array(data, name: str) -> np.ndarray:
    found = data.GetArray(name)
    assert found is not None, f"no array {name!r}"
    return vtk_to_numpy(found)


def test_every_snapshot_is_a_time_step(tiny, reader):
    rf = open_run(tiny.crushable)
    expected = [rf.snapshot(k)["t"] for k in range(rf.snapshots)]
    assert len(times(reader)) == rf.snapshots >= 3
    np.testing.assert_allclose(times(reader), expected, rtol=1e-12)


@pytest.mark.parametrize("which", [0, -1])  # the sample's state, and after the breaks
def test_disks_contacts_and_walls_read_back(tiny, reader, which):
    rf = open_run(tiny.crushable)
    snap = rf.snapshot(which)
    got = blocks(reader, times(reader)[which])
    assert set(got) == {"disks", "contacts", "walls"}
    n = len(snap["radius"])

    disks = got["disks"]
    assert disks.GetNumberOfPoints() == disks.GetNumberOfCells() == n
    points = vtk_to_numpy(disks.GetPoints().GetData())
    np.testing.assert_array_equal(points[:, :2], snap["pos"])
    assert np.all(points[:, 2] == 0.0)
    np.testing.assert_array_equal(point_ids(disks, (VTK_VERTEX, VTK_POLY_VERTEX))[:, 0],
                                  np.arange(n))
    pd = disks.GetPointData()
    np.testing.assert_array_equal(array(pd, "radius"), snap["radius"])
    np.testing.assert_array_equal(array(pd, "generation"), snap["generation"])
    np.testing.assert_array_equal(array(pd, "id"), snap["ids"])
    np.testing.assert_array_equal(array(pd, "marked"), snap["marked"])
    velocity = array(pd, "velocity")
    assert velocity.shape == (n, 3)  # a 3-vector, z = 0
    np.testing.assert_array_equal(velocity[:, :2], snap["vel"])
    assert np.all(velocity[:, 2] == 0.0)

    contacts = got["contacts"]
    with h5py.File(tiny.crushable, "r") as f:  # the loaded contacts the run file holds
        name = sorted(f["snapshots"])[which]
        loaded = int((f[f"snapshots/{name}/contacts/fn"][()] != 0).sum())
    assert contacts.GetNumberOfCells() == loaded == len(snap["fn"]) > 20
    np.testing.assert_array_equal(point_ids(contacts, (VTK_LINE, VTK_POLY_LINE)), snap["pairs"])
    np.testing.assert_array_equal(vtk_to_numpy(contacts.GetPoints().GetData())[:, :2],
                                  snap["pos"])
    np.testing.assert_array_equal(array(contacts.GetCellData(), "fn"), snap["fn"])
    np.testing.assert_array_equal(array(contacts.GetCellData(), "fs"), snap["fs"])

    walls = got["walls"]
    seg = snap["seg"]
    assert walls.GetNumberOfCells() == len(seg) == 4  # the oedometer's box and platen
    ends = vtk_to_numpy(walls.GetPoints().GetData())[point_ids(walls, (VTK_LINE,
                                                                         VTK_POLY_LINE))]
    np.testing.assert_array_equal(ends[:, :, :2].reshape(-1, 4), seg)


def test_a_snapshot_without_loaded_contacts_has_no_contacts_block(tmp_path):
    from crushsim.output.hdf5 import RunWriter

    path = tmp_path / "loose.h5"
    with RunWriter(path, "seed = 1", {}) as w:
        w.write_snapshot(0, 0.0, {"x": np.array([0.0, 3.0]), "y": np.zeros(2),
                                  "r": np.ones(2), "vx": np.zeros(2), "vy": np.zeros(2),
                                  "pair_i": np.zeros(0, np.int64),
                                  "pair_j": np.zeros(0, np.int64), "fn": np.zeros(0),
                                  "walls": np.array([[-1.0, -1.0, 4.0, -1.0]])})
    r = vtk.vtkXdmfReader()
    r.SetFileName(str(write_xdmf(path)))
    r.UpdateInformation()
    got = blocks(r, times(r)[0])
    assert set(got) == {"disks", "walls"} and got["disks"].GetNumberOfPoints() == 2
