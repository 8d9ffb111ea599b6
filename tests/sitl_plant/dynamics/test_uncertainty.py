"""The paper's uncertainties: coefficient scaling and the moment disturbance."""

import math

import numpy as np
import pytest

from sitl_plant.config import Uncertainty
from sitl_plant.dynamics.rigid_body import forces_and_moments
from sitl_plant.engine.thrust import thrust_n
from sitl_plant.trim.solver import TrimRequest, trim

ON = Uncertainty(True, 0.5, 0.5 * math.pi, True, (5000.0, 12000.0, 15000.0), 1.0)
OFF = Uncertainty(False, 0.5, 0.5 * math.pi, False, (5000.0, 12000.0, 15000.0), 1.0)
COEFF_ONLY = Uncertainty(True, 0.5, 0.5 * math.pi, False, (5000.0, 12000.0, 15000.0), 1.0)


def aero_only(model, x, t_s, throttle):
    """Forces and moments with the thrust removed from X."""
    fm = np.array(
        forces_and_moments(x, throttle, t_s, model.params, model.tables, model.engine)[:6]
    )
    from sitl_plant.dynamics.rigid_body import air_data

    mach = air_data(x, model.params)[4]
    fm[0] -= thrust_n(model.engine, x[13], -x[12], mach)
    return fm


@pytest.fixture(scope="module")
def state_and_throttle(standard_model):
    result = trim(TrimRequest(200.0, 4000.0), standard_model)
    x = result.state().x.copy()
    x[7:10] = (0.1, 0.05, -0.08)  # rates make every coefficient non-trivial
    x[15] = math.radians(3.0)
    return x, result.command.throttle_frac


@pytest.mark.parametrize("t_s", [0.5, 1.0, 2.0, 3.0, 7.3])
def test_every_coefficient_follows_one_plus_half_sine(make_plant_model, state_and_throttle, t_s):
    """GIVEN coefficient scaling on WHEN evaluated at t THEN every force and moment is
    (1 + 0.5 sin(0.5 pi t)) times the nominal one."""
    x, thr = state_and_throttle
    nominal = aero_only(make_plant_model(uncertainty=OFF), x, t_s, thr)
    scaled = aero_only(make_plant_model(uncertainty=COEFF_ONLY), x, t_s, thr)
    factor = 1.0 + 0.5 * math.sin(0.5 * math.pi * t_s)
    np.testing.assert_allclose(scaled, factor * nominal, rtol=1e-12)


@pytest.mark.parametrize("t_s", [0.0, 1.0, 2.5, 4.712])
def test_moment_disturbance_is_the_papers_d_of_t(make_plant_model, state_and_throttle, t_s):
    """GIVEN both uncertainties on WHEN compared with coefficient scaling alone THEN the
    moments differ by [0.5, 1.2, 1.5] 1e4 sin(t) N m and the forces not at all."""
    x, thr = state_and_throttle
    both = aero_only(make_plant_model(uncertainty=ON), x, t_s, thr)
    coeff = aero_only(make_plant_model(uncertainty=COEFF_ONLY), x, t_s, thr)
    np.testing.assert_allclose(both[:3], coeff[:3], rtol=1e-14)
    np.testing.assert_allclose(
        both[3:] - coeff[3:], np.array([0.5, 1.2, 1.5]) * 1e4 * math.sin(t_s), atol=1e-6
    )
