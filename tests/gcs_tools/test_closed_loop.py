"""The paper scenario flown in process on truth feedback: the issue's acceptance figures.

Thresholds are the project's stated goals for the paper scenario (Morelli onboard model,
the plant's real actuator limits); they come from the requirement, not from a run.
"""

import dataclasses
import functools
import json
import math

import numpy as np
import pytest

from autopilot.config import load_autopilot_config
from autopilot.control import layout as ct
from autopilot.control.layout import GN_RATE_GAP
from autopilot.flight.targets import target_at
from gcs_tools.closed_loop import fly, frame_plan, log_of, prepare, truth_law, truth_schedule
from gcs_tools.metrics import AXES
from gcs_tools.offline import loop
from gcs_tools.offline.run import start_run
from gcs_tools.scenario import load_scenario
from gcs_tools.sitl import main as sitl_main
from gcs_tools.sitl import run_metrics
from sitl_plant.config import load_plant_config

from ..conftest import CONFIGS  # noqa: TID252


@functools.cache
def flown(controller: str, uncertainty: bool, rate_limits: bool = True) -> dict:
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(
        uncertainty
    )
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    setup = prepare(
        scenario,
        controller,
        load_plant_config(CONFIGS / "plant.toml"),
        autopilot,
        rate_limits=rate_limits,
    )
    return run_metrics(fly(setup))


def test_every_run_completes_inside_the_envelope():
    for controller in ("tsmc", "baseline"):
        for uncertainty in (False, True):
            m = flown(controller, uncertainty)
            assert not m["diverged"], (controller, uncertainty)
            assert m["sim_s"] == pytest.approx(20.0)
            assert m["min_airspeed_m_s"] > 120.0


def test_tsmc_without_uncertainty_settles_to_0_02_deg():
    """GIVEN no uncertainty WHEN the TSMC flies the paper schedule THEN max |e1| over the last
    2 s is at most 0.02 deg on alpha, beta and phi."""
    final = flown("tsmc", False)["e1_final_deg"]
    for axis in AXES:
        assert final[axis] <= 0.02, (axis, final)


def test_tsmc_with_uncertainty_meets_the_rms_and_final_bounds():
    """GIVEN the paper's uncertainties WHEN the TSMC flies THEN RMS e1 <= 0.6 / 0.35 / 2.0 deg
    (alpha / beta / phi) and the final error <= 0.1 deg on every axis."""
    m = flown("tsmc", True)
    for axis, bound in zip(AXES, (0.6, 0.35, 2.0), strict=True):
        assert m["e1_rms_deg"][axis] <= bound, (axis, m["e1_rms_deg"])
    for axis in AXES:
        assert m["e1_final_deg"][axis] <= 0.1, (axis, m["e1_final_deg"])


def test_tsmc_beats_the_baseline_under_uncertainty_with_identical_shared_gains():
    """GIVEN both controllers on the same uncertain run THEN the TSMC has the lower RMS e1 on
    every axis and the lower control activity (integral of |du/dt|) on every surface."""
    tsmc, base = flown("tsmc", True), flown("baseline", True)
    for axis in AXES:
        assert tsmc["e1_rms_deg"][axis] < base["e1_rms_deg"][axis], axis
    for surface in ("elevator", "aileron", "rudder"):
        assert tsmc["iadu_deg"][surface] < base["iadu_deg"][surface], surface


def test_rate_aware_anti_windup_is_what_lowers_the_uncertain_alpha_and_beta_error():
    """Ablation: GIVEN the TSMC with its anti-windup on position limits only (margin inf)
    THEN the uncertain run's alpha and beta RMS are higher than with the rate-aware test,
    the alpha RMS by more than 0.03 deg and the beta RMS by more than a third."""
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(True)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml",
        overrides={
            "onboard_model.loading": scenario.autopilot_loading,
            "control.tsmc.rate_anti_windup_margin": float("inf"),
        },
    )
    assert autopilot.tsmc.packed[GN_RATE_GAP].tolist() == [float("inf")] * 3
    plain = run_metrics(
        fly(prepare(scenario, "tsmc", load_plant_config(CONFIGS / "plant.toml"), autopilot))
    )["e1_rms_deg"]
    rate_aware = flown("tsmc", True)["e1_rms_deg"]
    assert plain["alpha"] > rate_aware["alpha"] + 0.03, (plain, rate_aware)
    assert plain["beta"] > 1.5 * rate_aware["beta"], (plain, rate_aware)


def test_without_rate_limits_both_controllers_track_and_the_tsmc_settles_closer():
    """Ablation: GIVEN no actuator rate limits and the uncertainties THEN both controllers stay
    within 1 deg RMS on every axis and the TSMC's final error is the smaller on every axis.
    (Without rate limits the baseline has the lower RMS; that is reported, not hidden.)"""
    tsmc = flown("tsmc", True, rate_limits=False)
    base = flown("baseline", True, rate_limits=False)
    for axis in AXES:
        assert tsmc["e1_rms_deg"][axis] < 1.0 and base["e1_rms_deg"][axis] < 1.0, axis
        assert tsmc["e1_final_deg"][axis] < base["e1_final_deg"][axis], axis


def test_shared_gains_are_identical_for_both_controllers():
    ap = load_autopilot_config(CONFIGS / "autopilot.toml")
    assert (ap.tsmc.k1 == ap.baseline.k1).all() and (ap.tsmc.k2 == ap.baseline.k2).all()
    assert ap.tsmc.ndo == ap.baseline.ndo and ap.tsmc.ntd == ap.baseline.ntd
    assert ap.tsmc.command_filter == ap.baseline.command_filter


def test_offline_command_writes_the_metrics_json(tmp_path, capsys):
    out = tmp_path / "m.json"
    rc = sitl_main(
        [
            "offline",
            "--scenario",
            str(CONFIGS / "scenarios" / "paper.toml"),
            "--controller",
            "baseline",
            "--uncertainty",
            "off",
            "--quiet",
            "--plant-config",
            str(CONFIGS / "plant.toml"),
            "--autopilot-config",
            str(CONFIGS / "autopilot.toml"),
            "--json",
            str(out),
        ]
    )
    assert rc == 0
    m = json.loads(out.read_text())
    for key in ("e1_rms_deg", "e1_peak_deg", "e1_final_deg"):
        assert set(m[key]) == {"alpha", "beta", "phi"}
    for key in ("iadu_deg", "max_surface_deg"):
        assert set(m[key]) == {"elevator", "aileron", "rudder"}
    for key in ("min_airspeed_m_s", "sim_s", "wall_s", "diverged"):
        assert key in m
    assert m["max_surface_deg"]["elevator"] <= 25.0 + 1e-9
    assert m["max_surface_deg"]["aileron"] <= 21.5 + 1e-9
    assert m["max_surface_deg"]["rudder"] <= 30.0 + 1e-9
    assert json.loads(capsys.readouterr().out) == m


def test_offline_set_overrides_an_autopilot_key_and_names_a_bad_one(tmp_path, capsys):
    """GIVEN --set on the offline command THEN the value reaches the flown config (the JSON
    equals the in-process run with the same override), and an unknown key exits 2 naming it."""
    out = tmp_path / "m.json"
    argv = [
        "offline",
        "--uncertainty",
        "on",
        "--quiet",
        "--json",
        str(out),
        "--autopilot-config",
        str(CONFIGS / "autopilot.toml"),
        "--plant-config",
        str(CONFIGS / "plant.toml"),
    ]
    assert sitl_main([*argv, "--set", "control.tsmc.rate_anti_windup_margin=inf"]) == 0
    capsys.readouterr()
    rms = json.loads(out.read_text())["e1_rms_deg"]
    assert rms["beta"] > 1.5 * flown("tsmc", True)["e1_rms_deg"]["beta"]
    assert sitl_main([*argv, "--set", "control.tsmc.no_such_gain=1"]) == 2
    assert "control.tsmc.no_such_gain" in capsys.readouterr().err


@functools.cache
def _short_setup(seconds: float = 9.0):
    """The nominal paper scenario cut to ``seconds`` (alpha 10 deg, phi 50 deg from 1 s)."""
    scenario = load_scenario(str(CONFIGS / "scenarios" / "paper.toml")).with_uncertainty(False)
    scenario = dataclasses.replace(scenario, duration_s=seconds)
    autopilot = load_autopilot_config(
        CONFIGS / "autopilot.toml", overrides={"onboard_model.loading": scenario.autopilot_loading}
    )
    return prepare(scenario, "tsmc", load_plant_config(CONFIGS / "plant.toml"), autopilot)


def _blind(setup, first: int, frames: int):
    """The truth loop with the estimate's alpha NaN for ``frames`` frames from ``first`` on.

    The frames are flown by the loop's own kernels (``gcs_tools.offline``); only the
    estimate handed to the flight computer in the fault is changed.
    """
    law = truth_law(setup)
    n, schedule = frame_plan(setup, law)
    flight = start_run(setup, schedule, n)
    run, rec = flight.run, flight.rec
    flight.fly(0, first)
    for k in range(first, first + frames):
        loop.truth_frame(run)
        run.flight.frame[0].given[0] = math.nan  # (EST_ALPHA)
        assert loop.finish_frame(run, rec, k) == loop.GO
    k, code = flight.fly(first + frames, n)
    return log_of(flight.log(k, code == loop.DIVERGED, 0.0))


def test_truth_loop_holds_then_re_engages_bumplessly_after_a_non_finite_estimate():
    """flight_step's contract on the truth loop: an unhealthy estimate holds the surfaces
    and freezes the controller; after a hold of more than one frame it re-engages from
    the current input, as at first engagement, with no jump in the command."""
    # GIVEN the nominal manoeuvre, settled at alpha 10 deg / phi 50 deg by t = 8 s
    setup = _short_setup()
    ref = fly(setup)
    k0, held = 2000, 5
    # WHEN the truth estimate is non-finite for five frames from t = 8 s
    log = _blind(setup, k0, held)
    # THEN before the fault the flight is the unfaulted one, bit for bit
    np.testing.assert_array_equal(log.command_rad[:k0], ref.command_rad[:k0])
    # AND during the fault the controller is held (output invalid) and the command is the
    # onboard actuator model's deflection at the fault, constant
    valid = log.diagnostics[:, ct.OUT_VALID]
    assert (valid[k0 : k0 + held] == 0.0).all()
    hold = log.command_rad[k0]
    assert not np.allclose(hold, ref.command_rad[k0], rtol=0, atol=1e-6)  # not the law's
    np.testing.assert_array_equal(log.command_rad[k0 : k0 + held], np.tile(hold, (held, 1)))
    # AND at the first healthy frame it re-engages: the filtered command restarts at the
    # current state (e1 = 0 but for one NTD step), as at first engagement
    k1 = k0 + held
    assert valid[k1] == 1.0
    assert np.abs(log.e1_rad[k1]).max() < 1e-6
    # AND the command moves no more than the law moves it in one step of the unfaulted
    # flight over the 0.4 s before the fault (bumpless)
    jump = np.abs(log.command_rad[k1] - hold)
    usual = np.abs(np.diff(ref.command_rad[k0 - 100 : k0], axis=0)).max(axis=0)
    assert (jump <= usual).all(), (np.degrees(jump), np.degrees(usual))
    # AND the flight goes on to the end inside the envelope and settles (0.02 deg)
    assert not log.diverged and log.time_s.size == ref.time_s.size
    assert np.degrees(np.abs(log.e1_rad[-1])).max() < 0.02


def test_truth_loop_flies_on_with_its_state_after_a_one_frame_hold():
    # GIVEN the same flight WHEN the truth estimate is non-finite for a single frame
    setup = _short_setup()
    log = _blind(setup, 2000, 1)
    # THEN that frame is held, and the next one steps the kept state: the tracking error
    # carries on from before (no restart of the filtered command at the state)
    assert log.diagnostics[2000, ct.OUT_VALID] == 0.0
    assert log.diagnostics[2001, ct.OUT_VALID] == 1.0
    # (the settled flight's e1 there is about 0.002 deg = 3.5e-5 rad, a restart's < 1e-6)
    assert np.abs(log.e1_rad[2001]).max() > 1e-5


def test_truth_schedule_gives_the_scenario_target_at_every_frame():
    # GIVEN the paper scenario and its trim, frames every 4 ms
    setup = _short_setup(20.0)
    trim_x1 = (setup.trim.condition.alpha_rad, 0.0, 0.0)
    schedule = truth_schedule(setup.scenario, trim_x1, 0.004)
    # THEN at every frame the schedule's target is the scenario's at t = k * dt, exactly
    for k in range(5000):
        current = target_at(schedule, k * 4000).current
        got = (current.alpha_rad, current.beta_rad, current.phi_rad)
        assert got == tuple(setup.scenario.targets_rad(k * 0.004, trim_x1)), k


def test_offline_takes_backstepping_as_an_alias_of_baseline(tmp_path, capsys):
    # GIVEN the old controller name on the command line
    out = tmp_path / "m.json"
    argv = ["offline", "--uncertainty", "off", "--quiet", "--json", str(out), "--controller"]
    # WHEN the offline loop flies it
    assert sitl_main([*argv, "backstepping"]) == 0
    # THEN it says on stderr that the name is an alias, and flies (and names) the baseline
    assert "--controller backstepping is an alias of baseline" in capsys.readouterr().err
    alias = json.loads(out.read_text())
    assert alias["controller"] == "baseline"
    assert sitl_main([*argv, "baseline"]) == 0
    assert capsys.readouterr().err == ""
    assert {k: v for k, v in alias.items() if k != "wall_s"} == {
        k: v for k, v in json.loads(out.read_text()).items() if k != "wall_s"
    }


def test_the_paper_scenario_flown_on_to_the_ground_ends_on_the_frame_before_impact():
    """GIVEN the nominal paper scenario flown on to 60 s: alpha -2 deg held from 10 s
    pushes the aircraft into a dive from 4 km WHEN it reaches the terrain (sea level)
    THEN the run ends there, diverged: every recorded altitude is above the ground and the
    last one is within the sink of one more frame of it (the next frame crossed it)."""
    setup = _short_setup(60.0)
    log = fly(setup)
    altitude_m = log.truth[:, 9]
    assert log.diverged
    assert 20.0 < log.time_s[-1] < 60.0 - 1.0
    assert np.all(altitude_m > 0.0)
    sink_per_frame_m = altitude_m[-2] - altitude_m[-1]
    assert 0.0 < altitude_m[-1] <= 1.5 * sink_per_frame_m
