"""The headline of ``slv-mdao dispersions``: the band first, a safe orbit, no "orbit"."""

from slv_mdao.post.dispersions_report import format_dispersions, nominal_band_note


def _summary(nominal_in_band: bool) -> dict:
    return {
        "samples": 2000,
        "seed": 1,
        "guidance": "closed_loop",
        "wall_time_s": 12.3,
        "probability_within_accuracy_band": 0.574,
        "probability_within_accuracy_band_95ci": [0.552, 0.595],
        "probability_safe_orbit": 0.9,
        "probability_safe_orbit_95ci": [0.88, 0.92],
        "probability_injection_targets": 0.549,
        "probability_injection_targets_95ci": [0.528, 0.571],
        "orbit_constraints": ["c01_final_velocity", "c07_flight_path_angle"],
        "probability_of_exceedance": {"c01_final_velocity": 0.4, "c03_axial_load": 0.1},
        "accuracy_band": {
            "insertion_apse": 20e3,
            "other_apse": 50e3,
            "inclination": 0.2,
            "safe_perigee": 200e3,
            "target_altitude_m": 600e3,
        },
        "nominal_within_accuracy_band": nominal_in_band,
        "nominal": {"perigee_altitude": 615.1e3, "apogee_altitude": 682.1e3},
    }


def test_the_band_comes_first_then_a_safe_orbit_then_the_injection_constraints():
    text = format_dispersions(_summary(True))
    band = text.index("P(within the accuracy band) = 0.5740 (95 %: 0.5520-0.5950)")
    safe = text.index("P(safe orbit, perigee >= 200 km) = 0.9000 (95 %: 0.8800-0.9200)")
    targets = text.index(
        "P(injection constraints c01_final_velocity, c07_flight_path_angle met) = 0.5490"
    )
    assert band < safe < targets
    assert "P(orbit)" not in text and "NOMINAL" not in text
    assert "most exceeded c01_final_velocity (0.400)" in text
    assert nominal_band_note(_summary(True)) is None


def test_a_nominal_design_outside_its_own_band_is_said_plainly():
    note = nominal_band_note(_summary(False))
    assert note == (
        "the NOMINAL design is outside its own accuracy band: 615.1 x 682.1 km against "
        "600 km +- 20 km (insertion apse), +- 50 km (other apse)"
    )
    assert format_dispersions(_summary(False)).endswith(note)


def test_a_trim_stage_is_named_right_after_the_band_it_was_judged_with():
    summary = {
        **_summary(True),
        "trim": {
            "delta_v": 60.0,
            "delta_v_used_percentiles_m_s": {"50": 24.11, "90": 60.0, "99": 60.0, "100": 60.0},
            "probability_budget_spent": 0.282,
        },
    }
    parts = format_dispersions(summary).split("; ")
    assert parts[0].endswith("P(within the accuracy band) = 0.5740 (95 %: 0.5520-0.5950)")
    assert parts[1] == (
        "after the trim stage's burns (budget 60 m/s, median used 24.1 m/s, all of it in "
        "0.282 of the flights)"
    )
    assert "trim" not in format_dispersions(_summary(True))
