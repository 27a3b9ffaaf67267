"""Case-file validation: every malformed field gives one message naming field and value."""

import re
import subprocess
import sys

import pytest

from slv_mdao.case import load_case
from slv_mdao.errors import InputError
from slv_mdao.testing import PAPER_CASE

TEXT = PAPER_CASE.read_text()


def write(tmp_path, text):
    f = tmp_path / "case.toml"
    f.write_text(text)
    return f


def test_paper_case_loads(paper_case):
    assert paper_case.initial_motors == {"stage1_motor": 12, "stage2_motor": 22}
    assert len(paper_case.variables) == 13
    assert paper_case.variables["coast2_time"].lower == 360.0
    assert paper_case.constraints["min_final_velocity"] == 7560.0


BAD = [
    (
        "orbit_altitude = 600.0e3",
        "orbit_altitude = 600.0e3\nsurprise = 1",
        "mission.surprise",
        "unknown key",
    ),
    ("payload_mass = 100.0", 'payload_mass = "heavy"', "mission.payload_mass", "number"),
    ("payload_mass = 100.0", "payload_mass = nan", "mission.payload_mass", "finite"),
    ("payload_mass = 100.0", "payload_mass = -100.0", "mission.payload_mass", "positive"),
    (
        "stage1_candidates = [11, 12, 13, 14]",
        "stage1_candidates = [11, 12, 13, 99]",
        r"catalog.stage1_candidates\[3\]",
        "unknown motor id",
    ),
    (
        "stage1_candidates = [11, 12, 13, 14]",
        "stage1_candidates = [11, 12, 21]",
        r"catalog.stage1_candidates\[2\]",
        "stage-2 motor",
    ),
    ("stage1_motor = 12", "stage1_motor = 14.5", "design.stage1_motor", "integer"),
    (
        "lower = 0.80\nupper = 1.20\ninitial = 0.90",
        "lower = 1.30\nupper = 1.20\ninitial = 0.90",
        "variables.motor_length.lower",
        "above upper",
    ),
    (
        "lower = 0.80\nupper = 1.20\ninitial = 0.90",
        "lower = 0.80\nupper = 1.20\ninitial = 1.90",
        "variables.motor_length.initial",
        "outside the bounds",
    ),
    ("lower = 70.0e5", "lower = 70.0", "variables.chamber_pressure.lower", "not physical"),
    ('units = "m/s"', 'units = "mm/s"', "variables.burn_rate.units", "must be"),
    ("max_burn_time = 65.0", "max_burn_time = inf", "constraints.max_burn_time", "finite"),
    ('atmosphere = "us1976"', 'atmosphere = "mars"', "model.atmosphere", "must be one of"),
    ('case_material = "D6AC"', 'case_material = "unobtainium"', "model.case_material", "unknown"),
    ("aerodynamics = true", 'aerodynamics = "yes"', "model.aerodynamics", "true or false"),
    ("pop_size = 100", "pop_size = 1", "optimizer.pop_size", ">= 2"),
    ('name = "gross_mass"', 'name = "beauty"', "objective.name", "expected one of"),
    (
        "max_pressure_factor = 1.1",
        "max_pressure_factor = -1.1",
        "parameters.max_pressure_factor",
        "not physical",
    ),
    ('propellant = "paper_composite"', 'propellant = "napalm"', "model.propellant", "unknown"),
    ("[mission]", "[mision]", "mision", "unknown key"),
]


@pytest.mark.parametrize("old, new, field, reason", BAD)
def test_bad_field(tmp_path, old, new, field, reason):
    assert old in TEXT
    with pytest.raises(InputError) as err:
        load_case(write(tmp_path, TEXT.replace(old, new, 1)))
    msg = str(err.value)
    assert re.search(rf"field '{field}'", msg), msg
    assert reason in msg, msg


def test_missing_section(tmp_path):
    start = TEXT.index("[constraints]")
    end = TEXT.index("[objective]")
    with pytest.raises(InputError, match="field 'constraints' = None: missing"):
        load_case(write(tmp_path, TEXT[:start] + TEXT[end:]))


def test_not_toml(tmp_path):
    with pytest.raises(InputError, match="not valid TOML"):
        load_case(write(tmp_path, TEXT + "\n[[[broken"))


def test_relative_user_catalog(tmp_path):
    from slv_mdao.data.catalog import load_catalog

    (tmp_path / "cat.csv").write_text(
        "\n".join(
            ln
            for ln in (PAPER_CASE.parents[1] / "slv_mdao/data/motors.csv").read_text().splitlines()
        )
    )
    case = load_case(write(tmp_path, TEXT.replace('file = "builtin"', 'file = "cat.csv"')))
    assert case.catalog.source == str(tmp_path / "cat.csv")
    assert case.catalog.ids() == load_catalog().ids()


def test_unknown_parameter_named_at_build(tmp_path):
    from slv_mdao.model.problem import build_problem

    line = "max_pressure_factor = 1.1"
    case = load_case(write(tmp_path, TEXT.replace(line, line + "\nflux_capacitor = 1.0")))
    with pytest.raises(InputError, match="parameters.flux_capacitor"):
        build_problem(case)
    case = load_case(write(tmp_path, TEXT.replace(line, line + "\ngrain_mass = 1.0")))
    with pytest.raises(InputError, match="computed by the model"):
        build_problem(case)


def test_cli_bad_case_exit_2_no_traceback(tmp_path):
    f = write(tmp_path, TEXT.replace("stage1_motor = 12", "stage1_motor = 99"))
    r = subprocess.run(
        [sys.executable, "-m", "slv_mdao.cli.main", "evaluate", str(f)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    assert "design.stage1_motor" in r.stderr and "99" in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1


def test_every_shipped_case_loads():
    from slv_mdao.model.problem import build_problem

    for f in sorted(PAPER_CASE.parent.glob("*.toml")):
        case = load_case(f)
        build_problem(case)  # parameters are checked against the model too


def test_docs_range_tables_are_the_scripts_output():
    """docs/case-files.md holds exactly what docs/tools/input_ranges.py prints."""
    import runpy

    root = PAPER_CASE.parents[1]
    tool = runpy.run_path(str(root / "docs" / "tools" / "input_ranges.py"))
    doc = (root / "docs" / "case-files.md").read_text()
    begin, end = tool["BEGIN"], tool["END"]
    assert doc.count(begin) == 1 and doc.count(end) == 1
    block = doc[doc.index(begin) + len(begin) : doc.index(end)]
    assert block == "\n" + tool["render"](), "run docs/tools/input_ranges.py and paste it"


def test_parameter_ranges_checked_at_load_and_for_overrides(tmp_path, paper_case):
    line = "max_pressure_factor = 1.1"
    with pytest.raises(InputError, match="parameters.specific_heat_ratio' = 1.0: is not phys"):
        load_case(write(tmp_path, TEXT.replace(line, line + "\nspecific_heat_ratio = 1.0")))
    with pytest.raises(InputError, match="--set nozzle_half_angle' = '0'"):
        paper_case.with_overrides({"nozzle_half_angle": "0"})
    case = paper_case.with_overrides({"safety_factor": "1.5", "dome_axis_ratio": "1.5"})
    assert case.parameters["safety_factor"] == 1.5 and case.parameters["dome_axis_ratio"] == 1.5


def test_paper_reference_is_kept_validated(paper_case):
    ref = paper_case.paper_reference
    assert ref["stage1_motor"] == 12 and ref["stage2_motor"] == 22
    assert ref["gross_mass"] == 23530.0 and ref["motor_length"] == 0.90


GUIDANCE_BAD = [
    ('[guidance]\nmode = "closed"\n', "guidance.mode", "must be one of"),
    ("[guidance]\nmode = 1\n", "guidance.mode", "must be a string"),
    (
        '[guidance]\nmode = "closed_loop"\nstage2_alpha_limit = 0.0\n',
        "guidance.stage2_alpha_limit",
        "not physical",
    ),
    (
        "[guidance]\nstage2_alpha_limit = 0.5\nignition_lead = 1.5\n",
        "guidance.ignition_lead",
        "not physical",
    ),
    ("[guidance]\nupdate_steps = 2.5\n", "guidance.update_steps", "an integer"),
    ("[guidance]\nupdate_steps = 0\n", "guidance.update_steps", ">= 1"),
    ("[guidance]\nprediction_steps = 2.5\n", "guidance.prediction_steps", "an integer"),
    ("[guidance]\nprediction_steps = 0\n", "guidance.prediction_steps", ">= 1"),
    ("[guidance]\nmodee = 1\n", "guidance.modee", "did you mean 'mode'"),
    ("[guidance]\nenergy_reserve = -5.0\n", "guidance.energy_reserve", "not physical"),
    ("[guidance]\nenergy_reserve = 1.0e5\n", "guidance.energy_reserve", "not physical"),
    (
        "[mission.accuracy]\ninsertion_apse = 0.0\n",
        "mission.accuracy.insertion_apse",
        "must be positive",
    ),
    ("[mission.accuracy]\nother_apse = 50.0e6\n", "mission.accuracy.other_apse", "not physical"),
    ("[mission.accuracy]\ninclination = nan\n", "mission.accuracy.inclination", "finite"),
    ("[mission.accuracy]\nperigee = 1.0\n", "mission.accuracy.perigee", "unknown key"),
    ("[trim]\ndelta_v = -1.0\n", "trim.delta_v", "not physical"),
    ("[trim]\ndelta_v = 60.0e3\n", "trim.delta_v", "looks like mm/s"),
    ('[trim]\ndry_mass = "15"\n', "trim.dry_mass", "must be a number"),
    ("[trim]\nspecific_impulse = 2157.0\n", "trim.specific_impulse", "not physical"),
    ("[trim]\naim = 1.5\n", "trim.aim", "not physical"),
    ("[trim]\ndeltav = 60.0\n", "trim.deltav", "did you mean 'delta_v'"),
]


@pytest.mark.parametrize("table, field, reason", GUIDANCE_BAD)
def test_bad_guidance_and_accuracy_fields(tmp_path, table, field, reason):
    with pytest.raises(InputError) as err:
        load_case(write(tmp_path, TEXT + "\n" + table))
    msg = str(err.value)
    assert f"field '{field}'" in msg, msg
    assert reason in msg, msg


def test_guidance_and_accuracy_defaults_and_values(tmp_path, paper_case):
    from slv_mdao.data.guidance import ACCURACY_DEFAULTS, GUIDANCE_DEFAULTS

    assert paper_case.guidance == GUIDANCE_DEFAULTS and paper_case.guidance["mode"] == "open_loop"
    assert paper_case.guidance_options() is None  # the paper's programme
    assert paper_case.accuracy == ACCURACY_DEFAULTS
    text = TEXT + '\n[guidance]\nmode = "closed_loop"\nupdate_steps = 4\n'
    text += "\n[mission.accuracy]\ninsertion_apse = 15.0e3\n"
    case = load_case(write(tmp_path, text))
    assert case.guidance["update_steps"] == 4
    assert case.guidance_options()["target_altitude"] == case.mission["orbit_altitude"]
    assert case.accuracy == {**ACCURACY_DEFAULTS, "insertion_apse": 15.0e3}
    # the effective case reads back the same
    again = load_case(write(tmp_path, case.to_toml()))
    assert again.guidance == case.guidance and again.accuracy == case.accuracy


def test_a_closed_loop_case_keeps_the_kick_s_energy_reserves(tmp_path, paper_case):
    """G1 and G2 apply to a closed-loop case, at [guidance] energy_reserve (its default, a
    case's value, a [constraints] limit of one of them, --set); not in open loop, nor with
    a reserve of 0."""
    from slv_mdao.data.guidance import GUIDANCE_DEFAULTS

    names = ("g1_kick_short_reserve", "g2_kick_excess_reserve")
    limits = ("min_kick_short_reserve", "min_kick_excess_reserve")
    assert not set(names) & set(paper_case.constraint_names)  # the paper's open loop
    closed = load_case(write(tmp_path, TEXT + '\n[guidance]\nmode = "closed_loop"\n'))
    assert set(names) <= set(closed.constraint_names)
    default = GUIDANCE_DEFAULTS["energy_reserve"]
    assert all(closed.constraints[k] == default and closed.limit_sources[k] == "guidance"
               for k in limits)  # fmt: skip
    own = TEXT + '\n[guidance]\nmode = "closed_loop"\nenergy_reserve = 40.0\n'
    case = load_case(write(tmp_path, own)).with_overrides({"min_kick_excess_reserve": "70"})
    assert case.constraints["min_kick_short_reserve"] == 40.0
    assert case.constraints["min_kick_excess_reserve"] == 70.0
    assert case.with_overrides({"guidance.energy_reserve": "55"}).constraints[limits[0]] == 55.0
    none = closed.with_overrides({"guidance.energy_reserve": "0"})
    assert not set(names) & set(none.constraint_names)
    opened = closed.with_overrides({"guidance.mode": "open_loop"})
    assert not set(names) & set(opened.constraint_names)
    with pytest.raises(InputError, match="guidance.energy_reserve"):
        closed.with_overrides({"guidance.energy_reserve": "lots"})
    with pytest.raises(InputError, match='applies with \\[guidance\\] mode = "closed_loop"'):
        paper_case.with_overrides({"min_kick_short_reserve": "50"})


def test_trim_table_defaults_and_values(tmp_path, paper_case):
    from slv_mdao.data.trim import TRIM_DEFAULTS

    assert paper_case.trim == {}  # the paper's vehicle has no trim stage
    case = load_case(write(tmp_path, TEXT + "\n[trim]\n"))
    assert case.trim == TRIM_DEFAULTS
    case = load_case(write(tmp_path, TEXT + "\n[trim]\ndelta_v = 80.0\ndry_mass = 12.0\n"))
    assert case.trim == {**TRIM_DEFAULTS, "delta_v": 80.0, "dry_mass": 12.0}
    again = load_case(write(tmp_path, case.to_toml()))  # the effective case reads back
    assert again.trim == case.trim


def test_closed_loop_flies_the_3d_flight_and_set_chooses_the_mode(tmp_path):
    from slv_mdao.testing import CASES_DIR

    text = (CASES_DIR / "polar_600km.toml").read_text() + '\n[guidance]\nmode = "closed_loop"\n'
    case = load_case(write(tmp_path, text))
    assert case.site and case.guidance_options()["mode"] == "closed_loop"
    # --set guidance.mode flies any case open or closed loop, written into the case
    polar = load_case(CASES_DIR / "polar_600km.toml")
    guided = polar.with_overrides({"guidance.mode": "closed_loop"})
    assert guided.guidance_options() == case.guidance_options()
    assert load_case(write(tmp_path, guided.to_toml())).guidance == guided.guidance
    assert guided.with_overrides({"guidance.mode": "open_loop"}).guidance_options() is None
    with pytest.raises(InputError, match="field '--set guidance.mode' = 'sideways': must be"):
        polar.with_overrides({"guidance.mode": "sideways"})


def test_a_trim_stage_s_budget_counts_toward_the_kick_s_energy_reserves(tmp_path):
    """A trim stage makes up or spends speed one for one at the apses: G1's and G2's limit
    is the energy reserve less its budget, and there are none when the budget covers it."""
    base = TEXT + '\n[guidance]\nmode = "closed_loop"\nenergy_reserve = 100.0\n'
    names = {"g1_kick_short_reserve", "g2_kick_excess_reserve"}
    part = load_case(write(tmp_path, base + "\n[trim]\ndelta_v = 60.0\n"))
    assert part.constraints["min_kick_short_reserve"] == pytest.approx(40.0)
    assert part.constraints["min_kick_excess_reserve"] == pytest.approx(40.0)
    whole = load_case(write(tmp_path, base + "\n[trim]\ndelta_v = 150.0\n"))
    assert not names & set(whole.constraint_names)
