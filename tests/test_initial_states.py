"""The initial states the mission sets on its blocks: poses, virtual times, paces and the
followers' integral states (Eq. 13)."""

import numpy as np

from drake_mon.scenario import CoordinationConfig
from drake_mon.systems.coordination import NominalTiming, TimeCoordination
from drake_mon.systems.uav import Uav


def test_uav_poses_are_set_per_vehicle():
    uav = Uav("uav", 3)
    ctx = uav.CreateDefaultContext()
    poses = np.array([[1.0, 2.0, 0.1], [3.0, 4.0, -0.2], [5.0, 6.0, 3.0]])
    uav.set_poses(ctx, poses)
    np.testing.assert_array_equal(uav.GetOutputPort("pose").Eval(ctx), poses.ravel())


def test_coordination_starts_at_the_nominal_pace():
    tc = TimeCoordination("tc", 4, [1, 3], CoordinationConfig(a=1.0, b=2.0, k=0.5))
    x0 = tc.initial_state([0.1, -0.2, 0.0, 0.3])
    # γ(0), γ̇(0) = 1, χ_I(0) = 1 for the two followers.
    np.testing.assert_array_equal(x0, [0.1, -0.2, 0.0, 0.3, 1, 1, 1, 1, 1, 1])
    ctx = tc.CreateDefaultContext()
    tc.set_state(ctx, x0)
    np.testing.assert_array_equal(tc.GetOutputPort("gamma").Eval(ctx), x0[:4])
    np.testing.assert_array_equal(tc.GetOutputPort("gamma_dot").Eval(ctx), np.ones(4))
    nominal = NominalTiming("nominal", 3)
    np.testing.assert_array_equal(nominal.initial_state([0.5, 0.0, -0.5]), [0.5, 0.0, -0.5])
    ctx = nominal.CreateDefaultContext()
    nominal.set_state(ctx, nominal.initial_state([0.5, 0.0, -0.5]))
    np.testing.assert_array_equal(nominal.GetOutputPort("gamma").Eval(ctx), [0.5, 0.0, -0.5])
    np.testing.assert_array_equal(nominal.GetOutputPort("gamma_dot").Eval(ctx), np.ones(3))
