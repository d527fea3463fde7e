"""SPEC §6 (a)–(c): the multibody frame moves the panhead nearly vertically, the uplift
moment gives the static uplift, and the equivalent masses at the panhead are close to
the TSG18F lumped pantograph's."""
import numpy as np
import pytest

from pantotaichi import InstanceSpec, Parameters, build_model
from pantotaichi.model import multibody as mbm


@pytest.fixture(scope="module")
def mb():
    return mbm.build_multibody(Parameters().pantograph)


def test_pivot_moves_nearly_vertically(mb):
    """(a) horizontal excursion of E over the working range 1.2–1.7 m below 10 mm."""
    heights = np.linspace(1.2, 1.7, 11)
    q = mbm.frame_configuration(mb, mbm.phi1_for_pivot_height(mb, heights))
    np.testing.assert_allclose(q[:, mbm.Y4], heights, atol=1e-9)
    assert np.ptp(q[:, mbm.X4]) < 0.010


def test_uplift_moment_gives_static_uplift():
    """(b) the solved T0 gives the static total contact force (110 N) at the working height."""
    m = build_model([InstanceSpec(), InstanceSpec(lk=0.1054), InstanceSpec(F0=52.0)])
    from pantotaichi.model import dynamics
    from pantotaichi.model.state import State
    c = dynamics.contacts(m, State.at_rest(m.q_static, m.qc_static), 0.0)
    np.testing.assert_allclose(c.F.sum(axis=1), 110.0, rtol=1e-9)
    assert np.all(m.design.T0 > 0)


def test_equivalent_masses_close_to_lumped(mb):
    """(c) head ≈ TSG18F head 10.31 kg, frame ≈ upper frame 6.15 kg (within 10 %)."""
    lumped = Parameters().lumped.masses
    phi1 = mbm.phi1_for_pivot_height(mb, [1.45])[0]
    eq = mbm.equivalent_head_mass(mb, phi1)
    assert eq["head"] == pytest.approx(lumped[0], rel=0.10)
    assert eq["frame"] == pytest.approx(lumped[1], rel=0.10)
