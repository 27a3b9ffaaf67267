"""Bad case files, catalogs and overrides through the command line: one line, exit 2.

Every case copies the paper case (and, for catalogs, the built-in ``motors.csv``) into
``tmp_path``, breaks one field the way users do (a unit slip, a zero, a NaN, a string, a
file that is not UTF-8 or not a catalog at all) and runs ``slv-mdao`` through the
``refused`` fixture: exit code 2, exactly one stderr line naming the field (or flag) and
its value, no traceback. The positive cases at the end check that the valid files,
including ones Excel writes with a byte order mark, still load.
"""

from pathlib import Path

import pytest

from slv_mdao.data.textfile import MAX_BYTES
from slv_mdao.testing import PAPER_CASE

TEXT = PAPER_CASE.read_text()
MOTORS = (Path(__file__).resolve().parents[1] / "slv_mdao" / "data" / "motors.csv").read_text()
ROW22 = "22,2,SRM-22,5080,5607,1.39,3.10,2776,64,79.38,220345,25.2,24,supplier C"
CATALOG_LINE = 'file = "builtin"'


def _edit(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _case(tmp_path: Path, text: str = TEXT, name: str = "case.toml") -> Path:
    f = tmp_path / name
    f.write_text(text, encoding="utf-8")
    return f


def _with_catalog(tmp_path: Path, data: bytes | str, name: str = "motors.csv") -> Path:
    """A copy of the paper case naming the catalog file ``data`` beside it."""
    cat = tmp_path / name
    if isinstance(data, str):
        cat.write_text(data, encoding="utf-8")
    else:
        cat.write_bytes(data)
    return _case(tmp_path, _edit(TEXT, CATALOG_LINE, f'file = "{name}"'))


# ------------------------------------------------------------------ case-file fields
#: (what, old text, new text, needles of the one line)
CASE_EDITS = [
    (
        "C2 limit in km",
        "min_final_velocity = 7560.0",
        "min_final_velocity = 7560.0\nmin_final_altitude = 600.0",
        ("constraints.min_final_altitude", "600.0", "looks like km (600 km = 600000 m)"),
    ),
    (
        "C2 limit through [parameters]",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nmin_final_altitude = 600.0",
        ("parameters.min_final_altitude", "600.0", "[constraints] min_final_altitude"),
    ),
    (
        "C5 limit through [parameters] under its input name",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nmax_dynamic_pressure_limit = 1e30",
        ("parameters.max_dynamic_pressure_limit", "1e+30", "[constraints]"),
    ),
    (
        "mission mass through [parameters]",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\npayload_mass = 5.0",
        ("parameters.payload_mass", "5.0", "[mission] payload_mass"),
    ),
    (
        "limit of zero",
        "max_axial_load_factor = 14.0",
        "max_axial_load_factor = 0.0",
        ("constraints.max_axial_load_factor", "0.0", "positive"),
    ),
    (
        "C5 limit in kPa",
        "max_dynamic_pressure = 85.0e3",
        "max_dynamic_pressure = 85.0",
        ("constraints.max_dynamic_pressure", "85.0", "looks like kPa"),
    ),
    (
        "C1 limit in km/s",
        "min_final_velocity = 7560.0",
        "min_final_velocity = 7.56",
        ("constraints.min_final_velocity", "7.56", "looks like km/s"),
    ),
    (
        "C14 limit of 1e300",
        "max_burn_time = 65.0",
        "max_burn_time = 1e300",
        ("constraints.max_burn_time", "1e+300", "not physical"),
    ),
    (
        "orbit altitude in km",
        "orbit_altitude = 600.0e3",
        "orbit_altitude = 600.0",
        ("mission.orbit_altitude", "600.0", "looks like km"),
    ),
    (
        "variable bound in bar",
        "lower = 70.0e5",
        "lower = 70.0",
        ("variables.chamber_pressure.lower", "70.0", "looks like bar"),
    ),
    (
        "case strength of zero",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\ncase_strength = 0",
        ("parameters.case_strength", "0.0", "not physical"),
    ),
    (
        "case strength in MPa",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\ncase_strength = 1520.0",
        ("parameters.case_strength", "1520.0", "looks like MPa"),
    ),
    (
        "gas constant of zero",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\ngas_constant = 0",
        ("parameters.gas_constant", "0.0", "not physical"),
    ),
    (
        "chamber temperature of zero",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nchamber_temperature = 0",
        ("parameters.chamber_temperature", "0.0", "not physical"),
    ),
    (
        "specific heat ratio of zero",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nspecific_heat_ratio = 0",
        ("parameters.specific_heat_ratio", "0.0", "above 1"),
    ),
    (
        "specific heat ratio of one",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nspecific_heat_ratio = 1.0",
        ("parameters.specific_heat_ratio", "1.0", "above 1"),
    ),
    (
        "Isp efficiency in per cent",
        "isp_efficiency = 0.935",
        "isp_efficiency = 50",
        ("parameters.isp_efficiency", "50.0", "looks like a percentage"),
    ),
    (
        "volumetric loading above one",
        "volumetric_loading = 0.721",
        "volumetric_loading = 5",
        ("parameters.volumetric_loading", "5.0", "strictly between 0 and 1"),
    ),
    (
        "safety factor below one",
        "max_pressure_factor = 1.1",
        "max_pressure_factor = 1.1\nsafety_factor = 0.5",
        ("parameters.safety_factor", "0.5", "between 1 and 3"),
    ),
    (
        "paper reference NaN",
        "gross_mass = 23530.0",
        "gross_mass = nan",
        ("paper_reference.gross_mass", "nan", "finite"),
    ),
    (
        "paper reference inf",
        "gross_mass = 23530.0",
        "gross_mass = inf",
        ("paper_reference.gross_mass", "inf", "finite"),
    ),
    (
        "paper reference string",
        "gross_mass = 23530.0",
        'gross_mass = "23530"',
        ("paper_reference.gross_mass", "'23530'", "a number"),
    ),
    (
        "paper reference unknown key",
        "gross_mass = 23530.0",
        "gross_mas = 23530.0",
        ("paper_reference.gross_mas", "23530.0", "did you mean 'gross_mass'"),
    ),
    (
        "paper reference motor not in the catalog",
        "stage1_motor = 12                    # Table 6",
        "stage1_motor = 99                    # Table 6",
        ("paper_reference.stage1_motor", "99", "stage-1 motor"),
    ),
    (
        "paper reference motor of the other stage",
        "stage1_motor = 12                    # Table 6",
        "stage1_motor = 22                    # Table 6",
        ("paper_reference.stage1_motor", "22", "stage-1 motor"),
    ),
    (
        "paper reference motor not an integer",
        "stage1_motor = 12                    # Table 6",
        "stage1_motor = 12.5                  # Table 6",
        ("paper_reference.stage1_motor", "12.5", "integer"),
    ),
    (
        "paper reference Isp in seconds",
        "stage3_isp = 2702.8",
        "stage3_isp = 275.6",
        ("paper_reference.stage3_isp", "275.6", "looks like s"),
    ),
    (
        "paper reference thrust in kN",
        "stage3_thrust = 33820.0",
        "stage3_thrust = 33.82",
        ("paper_reference.stage3_thrust", "33.82", "looks like kN"),
    ),
    (
        "paper reference mass fraction of one",
        "stage3_mass_fraction = 0.854",
        "stage3_mass_fraction = 1.0",
        ("paper_reference.stage3_mass_fraction", "1.0", "strictly between 0 and 1"),
    ),
]


@pytest.mark.parametrize(
    "old, new, needles", [c[1:] for c in CASE_EDITS], ids=[c[0] for c in CASE_EDITS]
)
def test_bad_case_field(refused, tmp_path, old, new, needles):
    refused(["evaluate", _case(tmp_path, _edit(TEXT, old, new))], *needles)


# ------------------------------------------------------------------ --set overrides
SETS = [
    ("case_strength=0", ("--set case_strength", "'0'", "parameters.case_strength")),
    ("gas_constant=0", ("--set gas_constant", "'0'", "not physical")),
    ("gas_constant=0.296", ("--set gas_constant", "looks like kJ/(kg K)")),
    ("chamber_temperature=0", ("--set chamber_temperature", "'0'", "not physical")),
    ("specific_heat_ratio=1", ("--set specific_heat_ratio", "'1'", "above 1")),
    ("specific_heat_ratio=0", ("--set specific_heat_ratio", "'0'", "above 1")),
    ("isp_efficiency=93.5", ("--set isp_efficiency", "'93.5'", "93.5 % = 0.935")),
    ("volumetric_loading=5", ("--set volumetric_loading", "'5'", "strictly between 0 and 1")),
    ("safety_factor=-1", ("--set safety_factor", "'-1'", "not physical")),
    ("max_dynamic_pressure_limit=1e30", ("--set max_dynamic_pressure_limit", "[constraints]")),
    ("min_final_altitude=600", ("--set min_final_altitude", "'600'", "looks like km")),
    ("max_axial_load_factor=0", ("--set max_axial_load_factor", "'0'", "positive")),
    ("orbit_altitude=600", ("--set orbit_altitude", "'600'", "looks like km")),
]


@pytest.mark.parametrize("item, needles", SETS, ids=[s[0] for s in SETS])
def test_bad_set(refused, item, needles):
    refused(["evaluate", PAPER_CASE, "--set", item], *needles)


def test_optimize_refuses_a_bad_paper_reference_before_running(refused, tmp_path):
    """A string in [paper_reference] used to crash optimize after the whole run."""
    case = _case(tmp_path, _edit(TEXT, "gross_mass = 23530.0", 'gross_mass = "heavy"'))
    out = tmp_path / "run"
    refused(
        ["optimize", case, "--pop", "4", "--gen", "1", "--out", out, "--quiet"],
        "paper_reference.gross_mass",
        "'heavy'",
        absent=(out,),
    )


# ------------------------------------------------------------------ catalogs
def _row(**cells: str) -> str:
    cols = ["id", "stage", "name", "grain_mass", "motor_mass", "diameter", "length", "isp"]
    cols += ["burn_time", "mass_flow", "thrust", "unit_cost", "lead_time", "origin"]
    vals = dict(zip(cols, ROW22.split(","), strict=True))
    vals.update(cells)
    return ",".join(vals[c] for c in cols)


CATALOG_ROWS = [
    ("diameter in mm", {"diameter": "1390"}, ("motor[22].diameter", "1390.0", "looks like mm")),
    ("unit cost 1e300", {"unit_cost": "1e300"}, ("motor[22].unit_cost", "1e+300")),
    ("grain mass 1e300", {"grain_mass": "1e300"}, ("motor[22].grain_mass", "1e+300")),
    ("isp in seconds", {"isp": "283.1"}, ("motor[22].isp", "283.1", "looks like s")),
    ("thrust in kN", {"thrust": "220.345"}, ("motor[22].thrust", "220.345", "looks like kN")),
    ("length negative", {"length": "-3.1"}, ("motor[22].length", "-3.1", "not physical")),
    ("burn time zero", {"burn_time": "0"}, ("motor[22].burn_time", "0.0", "not physical")),
    ("lead time NaN", {"lead_time": "nan"}, ("motor[22].lead_time", "nan", "finite")),
    ("mass flow inf", {"mass_flow": "inf"}, ("motor[22].mass_flow", "inf", "finite")),
]


@pytest.mark.parametrize(
    "cells, needles", [c[1:] for c in CATALOG_ROWS], ids=[c[0] for c in CATALOG_ROWS]
)
def test_bad_catalog_cell(refused, tmp_path, cells, needles):
    case = _with_catalog(tmp_path, _edit(MOTORS, ROW22, _row(**cells)))
    refused(["evaluate", case], *needles)


def test_long_cell_is_cut_in_the_message(refused, tmp_path):
    case = _with_catalog(tmp_path, _edit(MOTORS, ROW22, _row(diameter="9" * 30 + "x" * 200)))
    line = refused(["evaluate", case], "motor[row ", "diameter", "...")
    assert "x" * 41 not in line


def test_secret_first_line_is_never_echoed(refused, tmp_path):
    secret = "SECRET-7f3a9c-do-not-print"
    case = _with_catalog(tmp_path, f"{secret}\nsecond line\n", name="notes.txt")
    line = refused(["evaluate", case], "catalog.file", "notes.txt", "not a motor catalog")
    assert "SECRET" not in line and "7f3a9c" not in line


@pytest.mark.parametrize(
    "content",
    [
        "root:x:0:0:root:/root:/bin/bash\ndaemon:x:1:1::/usr/sbin:/usr/sbin/nologin\n",
        "# a comment\n127.0.0.1 localhost,ip6-localhost\n",
        "id,name,token\n1,admin,hunter2\n",
    ],
    ids=["passwd", "hosts", "csv-of-something-else"],
)
def test_not_a_catalog(refused, tmp_path, content):
    case = _with_catalog(tmp_path, content, name="other.csv")
    line = refused(["evaluate", case], "catalog.file", "other.csv", "not a motor catalog")
    for word in ("daemon", "nologin", "bash", "127.0.0.1", "localhost", "hunter2", "admin"):
        assert word not in line


def test_misspelled_column_of_a_real_header_is_named(refused, tmp_path):
    case = _with_catalog(tmp_path, _edit(MOTORS, "diameter[m]", "diametre[m]"))
    refused(["evaluate", case], "header", "diametre[m]", "unknown column")


@pytest.mark.parametrize(
    "data, needles",
    [
        (MOTORS.replace("supplier A", "suppli\u00e9r A").encode("latin-1"), ("not UTF-8",)),
        (b"\x00\x01\x02\x03" * 64, ("not a text file",)),
        (b"\xff\xfe" + MOTORS.encode("utf-16-le"), ("not a text file",)),
    ],
    ids=["latin-1", "binary", "utf-16"],
)
def test_catalog_not_utf8_text(refused, tmp_path, data, needles):
    case = _with_catalog(tmp_path, data)
    line = refused(["evaluate", case], "catalog.file", "motors.csv", *needles)
    assert "supplier" not in line


def test_catalog_latin1_names_offset_and_advice(refused, tmp_path):
    data = MOTORS.replace("supplier A", "suppli\u00e9r A").encode("latin-1")
    offset = data.index(b"\xe9")
    refused(
        ["evaluate", _with_catalog(tmp_path, data)],
        f"offset {offset}",
        "save it as UTF-8",
    )


def test_catalog_folder(refused, tmp_path):
    (tmp_path / "cats").mkdir()
    case = _case(tmp_path, _edit(TEXT, CATALOG_LINE, 'file = "cats"'))
    refused(["evaluate", case], "catalog.file", "cats", "folder, not a regular file")


@pytest.mark.skipif(not Path("/dev/zero").exists(), reason="no /dev/zero")
def test_catalog_device_is_refused_before_reading(refused, tmp_path):
    case = _case(tmp_path, _edit(TEXT, CATALOG_LINE, 'file = "/dev/zero"'))
    refused(["evaluate", case], "catalog.file", "/dev/zero", "not a regular file")


def test_catalog_too_large(refused, tmp_path):
    big = MOTORS + ("# padding " + "x" * 90 + "\n") * (MAX_BYTES // 100 + 1)
    refused(["evaluate", _with_catalog(tmp_path, big)], "catalog.file", "bytes", "at most")


def test_catalog_missing(refused, tmp_path):
    case = _case(tmp_path, _edit(TEXT, CATALOG_LINE, 'file = "nowhere.csv"'))
    refused(["evaluate", case], "catalog.file", "nowhere.csv", "cannot be read")


# ------------------------------------------------------------------ case files themselves
@pytest.mark.parametrize(
    "data, needles",
    [
        (TEXT.replace("SI units", "SI units \u00b0").encode("latin-1"), ("not UTF-8", "line 4")),
        (b"\x00" * 100, ("not a text file",)),
        (TEXT.encode("utf-16"), ("not a text file",)),
    ],
    ids=["latin-1", "binary", "utf-16"],
)
def test_case_file_not_utf8_text(refused, tmp_path, data, needles):
    f = tmp_path / "case.toml"
    f.write_bytes(data)
    refused(["evaluate", f], "'file'", "case.toml", *needles)


def test_case_file_folder_and_size(refused, tmp_path):
    (tmp_path / "dir.toml").mkdir()
    refused(["evaluate", tmp_path / "dir.toml"], "dir.toml", "folder")
    big = _case(tmp_path, TEXT + ("# " + "x" * 98 + "\n") * (MAX_BYTES // 100 + 1), "big.toml")
    refused(["evaluate", big], "big.toml", "at most")


# ------------------------------------------------------------------ what still loads
def test_bom_case_file_loads(tmp_path):
    from slv_mdao.case import load_case

    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + TEXT.encode("utf-8"))
    case = load_case(f)
    assert case.initial_motors == {"stage1_motor": 12, "stage2_motor": 22}
    assert case.paper_reference["gross_mass"] == 23530.0


def test_bom_catalog_loads(tmp_path):
    """Excel writes a byte order mark at the start of a CSV file."""
    from slv_mdao.case import load_case
    from slv_mdao.data.catalog import load_catalog

    case = load_case(_with_catalog(tmp_path, b"\xef\xbb\xbf" + MOTORS.encode("utf-8")))
    assert case.catalog.motors == load_catalog().motors


def test_utf8_names_in_catalog_load(tmp_path):
    from slv_mdao.case import load_case

    case = load_case(_with_catalog(tmp_path, MOTORS.replace("supplier A", "suppli\u00e9r A")))
    assert case.catalog[11].origin == "suppli\u00e9r A"


@pytest.mark.parametrize("path", sorted(PAPER_CASE.parent.glob("*.toml")), ids=lambda p: p.name)
def test_shipped_cases_load(path):
    from slv_mdao.case import load_case

    case = load_case(path)
    assert case.parameters and case.constraints
