"""The solved jump's ``coordinates.mot`` (as msk writes it), replayed frame by frame on the
exported OpenSim model in OpenSim 4.6: the centre of mass follows this model's within 1 mm."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from msk_model import JumpModel
from msk_model.export import export_model
from msk_services.results import write_mot
from tests.jump_replay import paper_jump

osim = pytest.importorskip("opensim")
pytestmark = pytest.mark.slow


def test_mot_replay_gives_the_same_com_height(model: JumpModel, tmp_path: Path) -> None:
    osim.Logger.removeFileSink()  # no opensim.log in the working directory
    traj = paper_jump(model)
    write_mot(tmp_path / "coordinates.mot", model, traj)
    (tmp_path / "model.osim").write_text(export_model(model, "osim"))
    om = osim.Model(str(tmp_path / "model.osim"))
    s = om.initSystem()
    motion = osim.Storage(str(tmp_path / "coordinates.mot"))
    om.getSimbodyEngine().convertDegreesToRadians(motion)  # what OpenSim's tools do
    cs = om.getCoordinateSet()
    columns = {}
    for name in model.coordinates:
        col = osim.ArrayDouble()
        motion.getDataColumn(name, col)
        columns[name] = np.array([col.get(i) for i in range(col.getSize())])
    assert motion.getSize() == traj.time.size > 250
    com_y = np.empty(traj.time.size)
    for k in range(traj.time.size):
        for name, col in columns.items():
            cs.get(name).setValue(s, float(col[k]), False)
        om.realizePosition(s)
        com_y[k] = om.calcMassCenterPosition(s).get(1)
    diff = np.abs(com_y - traj.com[:, 1])
    print(f"\nCOM height over {traj.time.size} frames ({traj.time[0]:.3f}-{traj.time[-1]:.3f} s,"
          f" {np.ptp(traj.com[:, 1]) * 100:.1f} cm of travel): max |diff| "
          f"{diff.max() * 1e3:.2e} mm")
    assert diff.max() < 1e-3
