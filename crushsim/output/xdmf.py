"""XDMF sidecar so ParaView (or VisIt) can open a run's snapshots: disks, contacts and walls.

``write_xdmf(run.h5)`` writes ``run.xdmf`` beside it: a temporal collection with, per
``/snapshots/NNNNNN`` group, a spatial collection of up to three grids (a multiblock data set in
ParaView, its blocks named as the grids):

``disks``
    a ``Polyvertex`` cell per disk at its centre (geometry ``XY`` from ``disks/pos``, z = 0); node
    attributes ``radius`` [m], ``generation``, ``id``, ``parent``, ``marked``, ``crushable``,
    ``spin`` [rad/s] and the vector ``velocity`` [m/s] (``disks/vel``, read as a 3-vector with
    z = 0). In ParaView, a ``Glyph`` filter (sphere, scaled by ``radius``, factor 2) draws the
    disks.
``contacts``
    a line cell per loaded disk-disk contact between the two centres (topology
    ``contacts/pairs`` on the disks' points), cell attributes ``fn`` and ``fs`` [N] (fn < 0: a
    bond in tension); absent from a snapshot without loaded contacts.
``walls``
    a line cell per wall segment (its end points read from ``walls/seg``).

Only light metadata goes into the XML; every ``DataItem`` points into the HDF5 file by a
relative path, so the two files move together. Read by VTK's ``vtkXdmfReader`` (ParaView's
"XDMF Reader"); ``tests/unit/test_vtk_readback.py`` reads it back with the ``vtk`` package.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py

from crushsim.output.hdf5 import SNAPSHOTS

#: per-disk datasets written as node attributes when a snapshot has them: (name, dataset)
NODE_SCALARS = (("radius", "disks/radius"), ("generation", "disks/generation"),
                ("id", "disks/ids"), ("parent", "disks/parent"), ("marked", "disks/marked"),
                ("crushable", "disks/crushable"), ("spin", "disks/spin"))
#: per-contact datasets written as cell attributes of the contacts' lines
CONTACT_SCALARS = (("fn", "contacts/fn"), ("fs", "contacts/fs"))


def _data_item(parent: ET.Element, h5_name: str, ds: h5py.Dataset,
               shape: tuple[int, ...] | None = None) -> None:
    """A DataItem reading ``ds`` (as ``shape``, the same values, where given)."""
    kind = ds.dtype.kind
    number_type = {"f": "Float", "i": "Int", "u": "UInt"}.get(kind, "Float")
    ET.SubElement(
        parent,
        "DataItem",
        Dimensions=" ".join(str(n) for n in (shape or ds.shape)),
        NumberType=number_type,
        Precision=str(ds.dtype.itemsize),
        Format="HDF",
    ).text = f"{h5_name}:{ds.name}"


HEADER = '<?xml version="1.0" ?>\n<Xdmf'


def written_by_crushsim(xdmf_path: Path, h5_path: Path) -> bool:
    """Whether ``xdmf_path`` is the sidecar ``write_xdmf`` wrote for ``h5_path``: its header,
    and every data item (if it has any) in that file."""
    with open(xdmf_path, "rb") as f:
        head = f.read(64 * 1024).decode("utf-8", "replace")
    if not head.startswith(HEADER):
        return False
    return 'Format="HDF"' not in head or f">{Path(h5_path).name}:/" in head


def _grid(parent: ET.Element, name: str, topology: str, n_cells: int) -> ET.Element:
    grid = ET.SubElement(parent, "Grid", Name=name, GridType="Uniform")
    ET.SubElement(grid, "Topology", TopologyType=topology, NumberOfElements=str(n_cells),
                  NodesPerElement="1" if topology == "Polyvertex" else "2")
    return grid


def _snapshot(series: ET.Element, name: str, snap: h5py.Group, h5: str) -> None:
    if "disks/pos" not in snap:  # written before the schema of format 2: nothing to show
        return
    step = ET.SubElement(series, "Grid", Name=f"snapshot_{name}", GridType="Collection",
                         CollectionType="Spatial")
    ET.SubElement(step, "Time", Value=repr(float(snap.attrs["t"])))
    pos = snap["disks/pos"]
    n = pos.shape[0]
    disks = _grid(step, "disks", "Polyvertex", n)
    _data_item(ET.SubElement(disks, "Geometry", GeometryType="XY"), h5, pos)
    for label, path in NODE_SCALARS:
        if path in snap and snap[path].shape == (n,):
            _attribute(disks, label, "Scalar", "Node", snap[path], h5)
    if "disks/vel" in snap:
        _attribute(disks, "velocity", "Vector", "Node", snap["disks/vel"], h5)
    if "contacts/pairs" in snap and snap["contacts/pairs"].shape[0]:
        pairs = snap["contacts/pairs"]
        contacts = _grid(step, "contacts", "Polyline", pairs.shape[0])
        _data_item(contacts.find("Topology"), h5, pairs)
        _data_item(ET.SubElement(contacts, "Geometry", GeometryType="XY"), h5, pos)
        for label, path in CONTACT_SCALARS:
            if path in snap:
                _attribute(contacts, label, "Scalar", "Cell", snap[path], h5)
    if "walls/seg" in snap and snap["walls/seg"].shape[0]:
        seg = snap["walls/seg"]
        walls = _grid(step, "walls", "Polyline", seg.shape[0])
        _data_item(ET.SubElement(walls, "Geometry", GeometryType="XY"), h5, seg,
                   shape=(2 * seg.shape[0], 2))  # (x0, y0, x1, y1) rows: two points each


def _attribute(grid: ET.Element, name: str, kind: str, center: str, ds: h5py.Dataset,
               h5: str) -> None:
    attribute = ET.SubElement(grid, "Attribute", Name=name, AttributeType=kind, Center=center)
    _data_item(attribute, h5, ds)


def write_xdmf(h5_path: Path) -> Path:
    """Write ``<stem>.xdmf`` beside ``h5_path`` and return its path."""
    h5_path = Path(h5_path)
    xdmf_path = h5_path.with_suffix(".xdmf")
    root = ET.Element("Xdmf", Version="2.0")
    domain = ET.SubElement(root, "Domain")
    series = ET.SubElement(domain, "Grid", Name="snapshots", GridType="Collection",
                           CollectionType="Temporal")
    with h5py.File(h5_path, "r") as f:
        snapshots = f[SNAPSHOTS] if SNAPSHOTS in f else {}
        for name in sorted(snapshots):
            _snapshot(series, name, snapshots[name], h5_path.name)
    ET.indent(root)
    partial = xdmf_path.with_name(xdmf_path.name + ".partial")  # renamed when whole
    partial.write_text(HEADER[:-len("<Xdmf")] + ET.tostring(root, encoding="unicode") + "\n")
    os.replace(partial, xdmf_path)
    return xdmf_path
