"""The EKF kernels' records survive the flat crossing into compiled code field by field."""

import numpy as np

from autopilot.estimation.layout import N_MEAS, N_PARAMS, Source
from autopilot.estimation.packing import (
    FrameSamples,
    KernelParams,
    pack_frame,
    pack_params,
    unpack_frame,
    unpack_params,
)
from autopilot.messages import (
    BaroSample,
    GpsSample,
    ImuSample,
    MagSample,
    PitotSample,
    SensorFrame,
    VaneSample,
)


def _distinct_params() -> KernelParams:
    """A record whose every number is different, so a swapped field cannot pass."""
    values, k = [], 1.0
    for name in KernelParams._fields:
        size = {"earth_field_ned_gauss": 3, "gate_nis": 7}.get(name)
        if size is None:
            values.append(k)
            k += 1.0
        else:
            values.append(np.arange(k, k + size))
            k += size
    return KernelParams(*values)


def test_params_round_trip_through_the_flat_vector():
    # GIVEN a record with 31 distinct numbers
    record = _distinct_params()
    # WHEN it is packed and rebuilt in compiled code
    packed = pack_params(record)
    back = unpack_params(packed)
    # THEN the vector holds 1..31 in field order and every field comes back
    np.testing.assert_array_equal(packed, np.arange(1.0, N_PARAMS + 1.0))
    assert not packed.flags.writeable
    for name, a, b in zip(KernelParams._fields, record, back, strict=True):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b), err_msg=name)


def test_ekf_params_pack_what_they_say(ekf_params):
    # GIVEN the configured EKF parameters
    back = unpack_params(ekf_params.packed)
    # THEN the kernels read the configured values by name
    assert back.gravity_m_s2 == ekf_params.gravity_m_s2
    np.testing.assert_array_equal(back.earth_field_ned_gauss, ekf_params.earth_field_ned_gauss)
    np.testing.assert_array_equal(back.gate_nis, ekf_params.gates_nis)
    assert back.gps_velocity_vertical_sigma_m_s == ekf_params.gps_velocity_vertical_sigma_m_s
    assert back.position_reset_sigma_m == ekf_params.gps_position_horizontal_sigma_m
    assert back.baro_bias_reset_sigma_m == ekf_params.initial_baro_bias_sigma_m
    assert back.vane_time_constant_s == ekf_params.vane_time_constant_s


def test_a_full_frame_round_trips_and_absent_sources_are_nan():
    # GIVEN a frame with every sensor, the GPS fix 0.1 s old
    v = np.arange(1.0, 22.0)
    full = SensorFrame(
        1_100_000,
        ImuSample(1_100_000, v[3:6], v[0:3]),
        MagSample(1_100_000, v[6:9]),
        BaroSample(1_100_000, v[9], v[10]),
        PitotSample(1_100_000, v[11]),
        VaneSample(1_100_000, v[12], v[13]),
        GpsSample(1_000_000, v[14:17], v[17:20]),
    )
    # WHEN it is packed and rebuilt
    meas, present = pack_frame(full)
    s = unpack_frame(meas)
    # THEN each sample is in its field and every source is present
    assert meas.shape == (N_MEAS,) and (present[list(Source)[:5]] == 1.0).all()
    expected = FrameSamples(
        v[0:3], v[3:6], v[6:9], v[9], v[10], v[11], v[12:14], v[14:17], v[17:20], 0.1
    )
    for name, a, b in zip(FrameSamples._fields, expected, s, strict=True):
        np.testing.assert_allclose(np.asarray(b), np.asarray(a), rtol=0, atol=1e-15, err_msg=name)
    # AND an IMU-only frame has NaN in every aiding field and nothing present
    meas, present = pack_frame(SensorFrame(0, ImuSample(0, v[3:6], v[0:3])))
    s = unpack_frame(meas)
    assert (present == 0.0).all()
    assert np.isnan(s.mag_b_gauss).all() and np.isnan(s.baro_pressure_pa)
    assert np.isnan(s.gps_age_s) and np.isnan(s.vanes_rad).all()
