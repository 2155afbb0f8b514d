"""Studies: every scenario of a study file x many sampled cars, in-process or on Dask, resumable."""

from .runner import FigureWriter, StudyRun, dask_client, run_chunk, run_study
from .scenarios import SCENARIO_COLUMNS, Chunk, Scenario, Study, load_study, road_seed
from .schema import (
    RENAMED,
    SCHEMA_VERSION,
    ControllerSpec,
    OutputsSpec,
    RoadSpec,
    SensorGrade,
    SimulationSpec,
    StudySpec,
    UncertaintyLevel,
    normalise_study,
    read_study,
    read_study_file,
    study_hash,
)
from .store import read_results, read_run, study_status
from .summary import headline, overview, problems, run_summary, summarise, write_study_md

__all__ = [
    "Study",
    "StudySpec",
    "Scenario",
    "Chunk",
    "StudyRun",
    "FigureWriter",
    "ControllerSpec",
    "UncertaintyLevel",
    "SensorGrade",
    "RoadSpec",
    "SimulationSpec",
    "OutputsSpec",
    "SCHEMA_VERSION",
    "RENAMED",
    "SCENARIO_COLUMNS",
    "load_study",
    "read_study",
    "read_study_file",
    "normalise_study",
    "study_hash",
    "road_seed",
    "run_chunk",
    "run_study",
    "dask_client",
    "read_results",
    "read_run",
    "study_status",
    "summarise",
    "run_summary",
    "overview",
    "headline",
    "problems",
    "write_study_md",
]
