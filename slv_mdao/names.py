"""Names used across the package: one place for each.

Motor slots, run-folder file names, objective and algorithm names. Every module reads
them from here; nothing else spells them out.
"""

from __future__ import annotations

from importlib.metadata import entry_points

#: The two catalog-motor design variables (stage 1, stage 2), in stage order.
MOTOR_SLOTS: tuple[str, str] = ("stage1_motor", "stage2_motor")


def motor_index_name(slot: str) -> str:
    """Promoted name of a slot's integer design variable (0-based candidate index)."""
    return f"{slot}_index"


#: The driver's case recorder of a run folder (``om.CaseReader`` reads it).
RECORDER_FILE = "cases.sqlite"
#: While ``optimize --resume`` replays a run, the recorded cases it replays (then removed).
REPLAY_SOURCE_FILE = "cases.replayed.sqlite"
#: ``--record`` of ``optimize`` and ``study``: which evaluated cases ``cases.sqlite`` holds
#: (mode -> what the run folder, its report and ``cases.csv`` say about it).
RECORD_MODES: dict[str, str] = {
    "all": "every evaluated case",
    "feasible": "only the feasible cases",
    "improving": "only the cases that improved the best design so far",
}
#: The record mode of ``optimize``, and of each point of ``study``, unless ``--record`` says.
OPTIMIZE_RECORD = "all"
STUDY_RECORD = "improving"
#: ``study --certify``: SLSQP starts per pair and iterations per start (``--starts``,
#: ``--maxiter``, which only go with ``--certify``), unless given.
CERTIFY_DEFAULTS: dict[str, int] = {"starts": 1, "maxiter": 200}
#: A run recording less than every case (``--record feasible|improving``) also logs every
#: evaluated case compactly here, for ``--resume`` (removed when the run finishes); while
#: a resume replays, the log it replays (then removed).
RESUME_LOG_FILE = "cases.resume-log"
REPLAY_LOG_FILE = "cases.resume-log.replayed"
#: The run's result: best design, evaluations, history (JSON).
RESULT_FILE = "result.json"
#: The effective case of a run or certificate folder (overrides applied).
CASE_FILE = "case.toml"
#: The effective settings of a run or certificate, written when it starts, and its status.
RUN_FILE = "run.json"
#: The lock of a run folder while a process writes it (holds the owner's pid).
LOCK_FILE = ".slv-mdao.lock"
#: The Markdown report of a run folder, its figures folder and its CSV of every case.
REPORT_FILE = "report.md"
FIGURES_DIR = "figures"
CASES_CSV = "cases.csv"
#: The certificate of ``slv-mdao enumerate`` (JSON), its report and figure.
CERTIFICATE_FILE = "certificate.json"
CERTIFICATE_REPORT = "certificate.md"
CERTIFICATE_FIGURE = "certificate.png"
#: The certificate's per-pair folders (``pairs/<m1>-<m2>/``) and each pair's result in it.
PAIRS_DIR = "pairs"
PAIR_RESULT_FILE = "pair.json"
#: The recorder of a pair's SLSQP starts (every evaluated case), in its folder.
PAIR_STARTS_RECORDING = "starts.sqlite"
#: A trade study of ``slv-mdao study``: one row per grid point (CSV and JSON), the point
#: folders (``points/<index>/``, each a run folder of ``optimize``), each point's row in
#: its folder, the study's report and its figures.
STUDY_CSV = "study.csv"
STUDY_JSON = "study.json"
STUDY_POINTS_DIR = "points"
#: Folder of a study point's reliability-based design (``study --reliability P``).
STUDY_RELIABILITY_DIR = "reliability"
POINT_RESULT_FILE = "point.json"
STUDY_REPORT = "study.md"
#: The performance chart of ``slv-mdao capability``: one row per orbit (CSV and JSON),
#: its figure, and the folder it goes in by default inside the run folder.
CAPABILITY_CSV = "capability.csv"
CAPABILITY_JSON = "capability.json"
CAPABILITY_FIGURE = "capability.png"
CAPABILITY_DIR = "capability"

#: ``slv-mdao dispersions RUN_DIR``: the summary (JSON) in the run folder, and the folder
#: of its samples (every sample's inputs and outputs, CSV) and figures.
DISPERSIONS_FILE = "dispersions.json"
DISPERSIONS_DIR = "dispersions"
DISPERSION_SAMPLES_FILE = "samples.csv"
#: ``slv-mdao optimize --reliability P``: the summary of the cycles (JSON) in the output
#: folder, each cycle a run folder (``cycle-<k>/``) with its calibration samples (CSV).
RELIABILITY_FILE = "reliability.json"
RELIABILITY_CYCLE_DIR = "cycle-{k}"
RELIABILITY_CALIBRATION_FILE = "calibration.csv"
#: The non-dominated designs of a multi-objective run (CSV) and its front figure.
PARETO_FILE = "pareto.csv"
PARETO_FIGURE = "pareto.png"
#: The single-objective runs of a multi-objective run (``ends/<objective>/``), whose best
#: designs seed its first population.
PARETO_ENDS_DIR = "ends"

#: Evidence stage (``result.json``'s ``evidence``): status of a pair a trajectory-free
#: bound excludes.
PROVEN_INFEASIBLE = "proven infeasible"
#: Status of a pair whose gross-mass floor is above the incumbent.
BOUNDED_OUT = "bounded out"
#: Status of an optimized pair with a feasible design.
FEASIBLE = "feasible"
#: Status of an optimized pair whose starts all ended infeasible.
INFEASIBLE = "infeasible from all starts"
#: Every status a row of the stage can have (``result.json``'s ``evidence``).
EVIDENCE_STATUSES = (PROVEN_INFEASIBLE, BOUNDED_OUT, FEASIBLE, INFEASIBLE)

#: Built-in objectives: name -> promoted output of the model it minimizes.
BUILTIN_OBJECTIVE_OUTPUTS: dict[str, str] = {
    "gross_mass": "gross_mass",
    "cost": "total_cost",
    "development_time": "development_time",
}
BUILTIN_OBJECTIVES: tuple[str, ...] = tuple(BUILTIN_OBJECTIVE_OUTPUTS)
#: Output a plug-in objective component must have.
PLUGIN_OBJECTIVE_OUTPUT = "objective"
#: Every objective output a recorder may hold, in the order they are looked for.
OBJECTIVE_OUTPUTS: tuple[str, ...] = (*BUILTIN_OBJECTIVE_OUTPUTS.values(), PLUGIN_OBJECTIVE_OUTPUT)

#: GA algorithms of ``[optimizer] algorithm``: pymoo's stock one and the pair-niching search.
ALGORITHMS: tuple[str, ...] = ("MixedVariableGA", "PairNichingGA")
#: ``[optimizer] evidence`` / ``--evidence``: ``pairs``, PairNichingGA's per-pair stage
#: after the search (every motor pair accounted for); ``none``, the search alone.
EVIDENCE_MODES: tuple[str, ...] = ("pairs", "none")

#: Entry-point group of user objective components (``pyproject.toml`` of a plug-in).
OBJECTIVE_ENTRY_POINT_GROUP = "slv_mdao.objectives"


def registered_objectives() -> dict[str, object]:
    """Objective components registered under :data:`OBJECTIVE_ENTRY_POINT_GROUP`."""
    return {ep.name: ep for ep in entry_points(group=OBJECTIVE_ENTRY_POINT_GROUP)}
