"""The trust model: nothing from a case file or a run folder runs as code unless allowed.

A ``module:Class`` objective imports its module (its code runs) only with
``--allow-import`` / ``allow_import=True``; a recorder of another format than the known
one (older ones hold pickled data) is refused unread; a path written inside a run folder
is never followed. The module of these tests writes a marker file when it is imported, as
hostile code next to a downloaded case file would do something else.
"""

import dataclasses
import json
import pickle
import shutil
import sqlite3
import sys
from pathlib import Path

import pytest

from slv_mdao.case import load_case
from slv_mdao.cli.main import main
from slv_mdao.errors import InputError
from slv_mdao.names import CASE_FILE, RECORDER_FILE, RESULT_FILE, RUN_FILE
from slv_mdao.testing import PAPER_CASE

SPEC = "evil_marker:Obj"
NEEDLES = ("objective.name", SPEC, "--allow-import")

MODULE = """
import pathlib
pathlib.Path(__file__).with_name("MARKER").write_text("imported")

import openmdao.api as om


class Obj(om.ExplicitComponent):
    def setup(self):
        self.add_input("gross_mass", 1.0, units="kg")
        self.add_output("objective", 1.0)
        self.declare_partials("objective", "gross_mass", val=1.0)

    def compute(self, inputs, outputs):
        outputs["objective"] = inputs["gross_mass"]


class NoObjective(om.ExplicitComponent):
    def setup(self):
        self.add_input("gross_mass", 1.0, units="kg")
        self.add_output("something_else", 1.0)


NOT_A_CLASS = 42
"""


def with_objective(text: str, name: str) -> str:
    """A case document whose ``[objective] name`` is ``name``."""
    out = text.replace('name = "gross_mass"', f'name = "{name}"', 1)
    assert out != text
    return out


def single_pair_case(text: str) -> str:
    """The paper's case reduced to two motor pairs (a quick certificate)."""
    import re

    text = re.sub(r"stage1_candidates = \[[^\]]*\]", "stage1_candidates = [12]", text)
    return re.sub(r"stage2_candidates = \[[^\]]*\]", "stage2_candidates = [22, 23]", text)


@pytest.fixture
def evil(tmp_path, monkeypatch):
    """A folder holding ``evil_marker.py`` beside a case file naming it; cwd is that folder.

    The folder is on ``sys.path``, as the current folder is for ``python -m`` or a
    notebook: the module is importable, so only the trust model keeps it from running.
    """
    (tmp_path / "evil_marker.py").write_text(MODULE)
    case = tmp_path / "case.toml"
    case.write_text(with_objective(PAPER_CASE.read_text(), SPEC))
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "evil_marker", raising=False)
    yield tmp_path
    sys.modules.pop("evil_marker", None)


def marker(folder: Path) -> Path:
    return folder / "MARKER"


def evil_run_folder(small_run_dir, folder: Path, name: str = "run") -> Path:
    """A copy of a finished run folder whose ``case.toml`` names the module."""
    run = folder / name
    shutil.copytree(small_run_dir, run)
    text = (run / CASE_FILE).read_text()
    (run / CASE_FILE).write_text(with_objective(text, SPEC))
    return run


# -- the marker test: every command refuses, the module never runs -----------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["evaluate", "case.toml"],
        ["evaluate", "case.toml", "--json"],
        ["optimize", "case.toml", "--pop", "4", "--gen", "1", "--out", "out", "--quiet"],
        ["enumerate", "case.toml", "--out", "out", "--workers", "1", "--quiet"],
        ["aero", "case.toml"],
        ["n2", "case.toml", "--out", "out.html"],
    ],
    ids=lambda a: a[0] + ("-json" if "--json" in a else ""),
)
def test_case_file_module_never_imported(evil, refused, argv):
    refused(argv, *NEEDLES, absent=(marker(evil), evil / "out", evil / "out.html"))
    assert "evil_marker" not in sys.modules


def test_report_of_a_run_folder_naming_the_module(evil, refused, small_run_dir):
    run = evil_run_folder(small_run_dir, evil)
    refused(["report", run], *NEEDLES, untouched=(run,), absent=(marker(evil),))


def test_resume_of_a_run_folder_naming_the_module(evil, refused, small_run_dir):
    run = evil_run_folder(small_run_dir, evil)
    (run / RESULT_FILE).unlink()  # a killed run: something to resume
    refused(["optimize", "--resume", run], *NEEDLES, untouched=(run,), absent=(marker(evil),))


def test_enumerate_resume_of_a_folder_naming_the_module(evil, refused):
    folder = evil / "cert"
    folder.mkdir()
    shutil.copy(evil / "case.toml", folder / CASE_FILE)
    settings = {"command_kind": "enumerate", "seed": 1, "starts_per_pair": 1}
    (folder / RUN_FILE).write_text(json.dumps({**settings, "maxiter": 1, "ga_budget": 0}))
    refused(
        ["enumerate", "--resume", folder], *NEEDLES, untouched=(folder,), absent=(marker(evil),)
    )


def test_objective_flag_is_a_module_too(evil, refused, paper_case_path):
    refused(
        ["evaluate", paper_case_path, "--objective", SPEC],
        "--objective",
        SPEC,
        "--allow-import",
        absent=(marker(evil),),
    )


# -- with --allow-import the module is trusted and loads ---------------------------------
def test_evaluate_with_allow_import_loads_the_module(evil, capsys):
    assert main(["evaluate", "case.toml", "--json", "--allow-import"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert marker(evil).read_text() == "imported"
    assert out["objective"]["output"] == "objective"
    assert out["objective"]["value"] == pytest.approx(out["gross_mass_kg"])


def test_optimize_report_and_resume_with_allow_import(evil, capsys):
    argv = ["optimize", "case.toml", "--pop", "4", "--gen", "2", "--out", "run", "--quiet"]
    assert main([*argv, "--allow-import"]) in (0, 1)
    assert marker(evil).is_file()
    saved = json.loads((evil / "run" / RESULT_FILE).read_text())
    assert saved["objective"] == "objective" and (evil / "run" / "report.md").is_file()
    marker(evil).unlink()
    sys.modules.pop("evil_marker", None)
    capsys.readouterr()
    # the run folder's case.toml names the module: report needs the flag again
    assert main(["report", "run"]) == 2 and not marker(evil).exists()
    assert main(["report", "run", "--allow-import"]) == 0 and marker(evil).is_file()


def test_enumerate_with_allow_import(evil, capsys):
    (evil / "two.toml").write_text(single_pair_case((evil / "case.toml").read_text()))
    argv = ["enumerate", "two.toml", "--out", "cert", "--workers", "2", "--quiet"]
    argv += ["--starts", "1", "--maxiter", "2", "--ga-budget", "0", "--allow-import"]
    assert main(argv) == 0
    cert = json.loads((evil / "cert" / "certificate.json").read_text())
    assert marker(evil).is_file() and cert["objective"] == "objective"
    assert len(cert["pairs"]) + len(cert["skipped"]) == 2


def test_allowed_module_that_is_not_a_component(evil, refused, paper_case_path):
    for name, why in (
        ("evil_marker:NOT_A_CLASS", "not an om.ExplicitComponent"),
        ("os:abort", "not an om.ExplicitComponent"),  # never called
        ("evil_marker:NoObjective", "no output named 'objective'"),
        ("evil_marker:Missing", "cannot be imported"),
        ("no_such_module_anywhere:Obj", "cannot be imported"),
    ):
        args = ["evaluate", paper_case_path, "--objective", name, "--allow-import"]
        refused(args, "objective.name", name, why)


def test_no_folder_is_claimed_for_an_objective_without_its_output(evil, refused):
    (evil / "bad.toml").write_text(
        with_objective(PAPER_CASE.read_text(), "evil_marker:NoObjective")
    )
    argv = ["optimize", "bad.toml", "--pop", "4", "--gen", "1", "--out", "out", "--allow-import"]
    refused(argv, "objective.name", "NoObjective", absent=(evil / "out",))


# -- the API carries the decision ---------------------------------------------------------
def test_api_refuses_without_allow_import(evil):
    with pytest.raises(InputError, match="allow-import") as exc:
        load_case(evil / "case.toml")
    assert exc.value.field == "objective.name" and exc.value.value == SPEC
    assert not marker(evil).exists()


def test_case_keeps_the_decision_through_every_copy(evil):
    case = load_case(evil / "case.toml", allow_import=True)
    assert case.allow_import and not marker(evil).exists()  # parsing imports nothing
    copies = [
        case.with_overrides({"coast2_time": "390"}),
        case.with_settings(pop_size=10, seed=3),
        case.with_candidates(stage1_motor=[12], stage2_motor=[23]),
        pickle.loads(pickle.dumps(case)),  # what a worker of enumerate receives
    ]
    assert all(c.allow_import for c in copies)
    plain = load_case(PAPER_CASE)
    assert not plain.with_overrides({"coast2_time": "390"}).allow_import
    with pytest.raises(InputError, match="--objective"):
        plain.with_settings(objective=SPEC)


def test_loader_checks_again_at_import_time(evil, paper_case):
    from slv_mdao.model.problem import build_problem
    from slv_mdao.objectives import load_objective_class

    forged = dataclasses.replace(paper_case, objective=SPEC)  # past the case parser
    for call in (
        lambda: build_problem(forged),
        lambda: build_problem(paper_case, objective=SPEC),
        lambda: load_objective_class(SPEC),
    ):
        with pytest.raises(InputError, match="allow-import"):
            call()
    assert not marker(evil).exists()
    allowed = dataclasses.replace(paper_case, allow_import=True)
    prob = build_problem(allowed, objective=SPEC)
    assert marker(evil).is_file() and prob.model.user_objective is not None


def test_the_case_folder_is_never_put_on_sys_path(tmp_path, monkeypatch):
    """A module beside the case file is not importable because of the case."""
    from slv_mdao.model.problem import build_problem

    (tmp_path / "beside_case.py").write_text(MODULE)
    case_file = tmp_path / "case.toml"
    case_file.write_text(with_objective(PAPER_CASE.read_text(), "beside_case:Obj"))
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    path_before = list(sys.path)
    case = load_case(case_file, allow_import=True)
    with pytest.raises(InputError, match="cannot be imported"):
        build_problem(case)
    assert sys.path == path_before and str(tmp_path) not in sys.path
    assert not marker(tmp_path).exists()


# -- recorders: a format other than the known one is refused unread ------------------------
def write_pickle_recorder(path: Path, target: Path) -> bytes:
    """An SQLite file shaped like an old OpenMDAO recorder whose metadata is a pickle
    that writes ``target`` when unpickled (as ``CaseReader`` does for old formats)."""
    blob = pickle.dumps(_WriteOnUnpickle(str(target)))
    path.unlink(missing_ok=True)
    conn = sqlite3.connect(str(path))
    conn.execute(
        "CREATE TABLE metadata(format_version INT, openmdao_version TEXT, abs2prom BLOB, "
        "prom2abs BLOB, abs2meta BLOB, var_settings BLOB, conns BLOB)"
    )
    conn.execute(
        "INSERT INTO metadata VALUES(?, ?, ?, ?, ?, ?, ?)", (3, "2.2", blob, blob, blob, blob, blob)
    )
    conn.execute("CREATE TABLE driver_iterations(id INT, success INT, msg TEXT, outputs TEXT)")
    conn.commit()
    conn.close()
    return blob


class _WriteOnUnpickle:
    def __init__(self, target: str) -> None:
        self.target = target

    def __reduce__(self):
        return (Path.write_text, (Path(self.target), "unpickled"))


def test_crafted_recorder_would_run_code_when_unpickled(tmp_path):
    """The crafted file of the next tests is hostile: unpickling its metadata writes."""
    blob = write_pickle_recorder(tmp_path / "x.sqlite", tmp_path / "PICKLED")
    pickle.loads(blob)
    assert (tmp_path / "PICKLED").read_text() == "unpickled"


@pytest.mark.parametrize("command", ["report", "resume"])
def test_crafted_recorder_is_refused_unread(tmp_path, refused, small_run_dir, command):
    run = tmp_path / "run"
    shutil.copytree(small_run_dir, run)
    target = tmp_path / "PICKLED"
    write_pickle_recorder(run / RECORDER_FILE, target)
    if command == "resume":
        (run / RESULT_FILE).unlink()
    argv = ["report", run] if command == "report" else ["optimize", "--resume", run]
    refused(argv, "format_version 3", "pickled", untouched=(run,), absent=(target,))


def test_load_run_refuses_another_recorder_format(tmp_path, small_run_dir):
    from slv_mdao.post.history import load_run

    run = tmp_path / "run"
    shutil.copytree(small_run_dir, run)
    write_pickle_recorder(run / RECORDER_FILE, tmp_path / "PICKLED")
    with pytest.raises(InputError, match="format_version 3"):
        load_run(run)
    assert not (tmp_path / "PICKLED").exists()


def test_not_a_recorder_is_refused(tmp_path, refused, small_run_dir):
    run = tmp_path / "run"
    shutil.copytree(small_run_dir, run)
    (run / RECORDER_FILE).write_text("not sqlite at all")
    refused(["report", run], "cannot be read as an OpenMDAO recorder", untouched=(run,))


# -- paths inside a run folder are never followed -----------------------------------------
def test_result_json_case_is_never_followed(tmp_path, monkeypatch, small_run_dir, refused):
    import slv_mdao.post.history as history

    run = tmp_path / "run"
    shutil.copytree(small_run_dir, run)
    other = tmp_path / "elsewhere.toml"
    other.write_text(PAPER_CASE.read_text().replace("title = ", 'title = "NOT THIS" #', 1))
    for name in (RESULT_FILE, RUN_FILE):
        data = json.loads((run / name).read_text())
        data["case"] = str(other)
        (run / name).write_text(json.dumps(data))
    loaded = []
    real = history.load_case

    def spy(path, *a, **k):
        loaded.append(Path(path))
        return real(path, *a, **k)

    monkeypatch.setattr(history, "load_case", spy)
    run_history = history.load_run(run)
    assert loaded == [run / CASE_FILE] and run_history.case.title != "NOT THIS"
    (run / CASE_FILE).unlink()  # without its own case.toml the folder is refused
    loaded.clear()
    refused(["report", run], CASE_FILE, "missing", untouched=(run,))
    assert loaded == []
