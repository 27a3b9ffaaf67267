"""The command-line interface: evaluate (table, JSON, time series), n2, aero, errors."""

import csv
import json
import subprocess
import sys

import pytest

from slv_mdao.cli.main import main


def test_evaluate_json(paper_case_path, capsys):
    assert main(["evaluate", str(paper_case_path), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("gross_mass_kg", "length_m", "design", "stage3", "trajectory", "constraints"):
        assert key in out
    for key in (
        "total_mass_kg",
        "grain_mass_kg",
        "structural_mass_kg",
        "mass_fraction",
        "thrust_vac_N",
        "isp_vac_m_s",
        "burn_time_s",
        "expansion_ratio",
        "exit_diameter_m",
        "grain_fineness",
    ):
        assert key in out["stage3"]
    for key in (
        "final_altitude_m",
        "final_velocity_m_s",
        "final_flight_path_angle_deg",
        "range_km",
        "max_dynamic_pressure_Pa",
        "max_axial_load_factor",
        "max_normal_load_factor",
        "pitchover_end_mach",
        "liftoff_thrust_to_weight",
        "stage3_thrust_to_weight",
    ):
        assert key in out["trajectory"]
    assert out["design"]["stage1_motor"] == 12
    assert abs(out["gross_mass_kg"] / 23530 - 1) < 0.005


def test_evaluate_set_and_timeseries(paper_case_path, tmp_path, capsys):
    f = tmp_path / "ts.csv"
    assert (
        main(
            [
                "evaluate",
                str(paper_case_path),
                "--json",
                "--set",
                "stage2_motor=23",
                "--set",
                "coast2_time=390",
                "--timeseries",
                str(f),
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["design"]["stage2_motor"] == 23 and out["design"]["coast2_time"] == 390.0
    rows = list(csv.DictReader(f.open()))
    assert len(rows) > 100
    assert float(rows[-1]["t"]) > 400.0


def test_table_output(paper_case_path, capsys):
    assert main(["evaluate", str(paper_case_path)]) == 0
    out = capsys.readouterr().out
    assert "gross lift-off mass" in out and "c14_burn_time" in out


@pytest.mark.parametrize(
    "args, field",
    [
        (["--set", "motor_length=9"], "--set motor_length"),
        (["--set", "motor_length=abc"], "--set motor_length"),
        (["--set", "nonsense=1"], "--set nonsense"),
        (["--set", "stage2_motor=12"], "--set stage2_motor"),
        (["--set", "novalue"], "--set"),
    ],
)
def test_bad_overrides_exit_2(paper_case_path, capsys, args, field):
    assert main(["evaluate", str(paper_case_path), *args]) == 2
    err = capsys.readouterr().err
    assert f"field '{field}'" in err and len(err.strip().splitlines()) == 1


def test_missing_case_file_exit_2(tmp_path):
    r = subprocess.run(
        [sys.executable, "-m", "slv_mdao.cli.main", "evaluate", str(tmp_path / "none.toml")],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 2 and "Traceback" not in r.stderr and "cannot be read" in r.stderr


def test_n2(paper_case_path, tmp_path):
    out = tmp_path / "n2.html"
    assert main(["n2", str(paper_case_path), "--out", str(out)]) == 0
    assert out.stat().st_size > 10_000 and "N2 diagram" in out.read_text()


def test_aero(paper_case_path, tmp_path, capsys):
    png = tmp_path / "aero.png"
    assert main(["aero", str(paper_case_path), "--plot", str(png)]) == 0
    assert png.stat().st_size > 5_000
    out = capsys.readouterr().out
    assert "configuration 0: full_stack" in out and "CD0 off" in out


def test_set_any_free_parameter(paper_case_path, capsys):
    assert main(["evaluate", str(paper_case_path), "--json", "--set", "safety_factor=1.5"]) == 0
    heavier = json.loads(capsys.readouterr().out)["stage3"]["structural_mass_kg"]
    assert main(["evaluate", str(paper_case_path), "--json"]) == 0
    base = json.loads(capsys.readouterr().out)["stage3"]["structural_mass_kg"]
    assert heavier > base * 1.1  # case and domes scale with the safety factor


@pytest.mark.slow  # a whole run (20-30 s on two loaded cores): CI's slow selection
def test_optimize_and_report_commands(paper_case_path, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(
        [
            "optimize",
            str(paper_case_path),
            "--pop",
            "8",
            "--gen",
            "2",
            "--seed",
            "3",
            "--algorithm",
            "MixedVariableGA",
            "--out",
            str(out),
            "--quiet",
        ]
    )
    text = capsys.readouterr().out
    saved = json.loads((out / "result.json").read_text())
    # exit code 0 with a feasible design, 1 when the budget found none (16 evaluations here)
    assert code == (0 if saved["best"] else 1)
    assert "MixedVariableGA: 17 evaluations" in text and (out / "report.md").is_file()
    assert main(["report", str(out), "--svg"]) == 0
    assert (out / "figures" / "flight.svg").is_file()
    assert main(["optimize", str(paper_case_path), "--pop", "1", "--out", str(out)]) == 2
    assert main(["report", str(tmp_path / "nothing")]) == 2


def test_the_interrupt_line_names_what_each_command_keeps():
    """optimize keeps result.json; enumerate and study say their own file."""
    from slv_mdao.cli.main import _stop_message
    from slv_mdao.names import CERTIFICATE_FILE, RESULT_FILE, STUDY_JSON
    from slv_mdao.storage.folder import RunInterrupted

    run = RunInterrupted("SIGINT")
    run.out_dir = "runs/a"
    assert RESULT_FILE in _stop_message(run, True)
    for kept, hint in ((CERTIFICATE_FILE, "enumerate"), (STUDY_JSON, "study")):
        exc = RunInterrupted("SIGINT")
        exc.out_dir, exc.kept = "runs/b", f"{kept}: what is done"
        exc.resume_hint = f"slv-mdao {hint} --resume runs/b"
        line = _stop_message(exc, True)
        assert kept in line and RESULT_FILE not in line and f"{hint} --resume" in line


def test_run_command_runs_a_command_in_process_and_raises_on_its_exit_code(capsys):
    from slv_mdao.cli.main import run_command

    run_command("cases")  # exit 0: returns
    assert "paper_100kg_600km" in capsys.readouterr().out
    with pytest.raises(SystemExit, match=r"slv-mdao evaluate no-such-case.toml: exit 2"):
        run_command("evaluate", "no-such-case.toml")
