"""The files of a run folder: their names, what each is (the folder's
``index.md``), and which of them a run writes (:data:`OUTPUTS`, the only
files it may remove). :mod:`cgda_gym.app.run` describes the folder whole.
"""

from __future__ import annotations

from pathlib import Path

from ..validation import read_text
from .config import INPUTS, ConfigError
from .milestones import MILESTONES
from .results import RESULT_FILE

__all__ = ["SETTINGS", "CHECKPOINT", "RESULT", "LEGACY_CHECKPOINT", "PLOTS", "VIDEO", "INDEX", "FILES",
           "OUTPUTS", "COPIES", "BENCH_ERROR", "settings_text"]

SETTINGS = "run.json"
CHECKPOINT = "checkpoint.npz"
RESULT = RESULT_FILE
#: The pickled checkpoint of cgda-gym 0.1: recognised, never loaded.
LEGACY_CHECKPOINT = "checkpoint.pkl"
PLOTS = ("convergence.png", "features.png")
VIDEO = "video"
INDEX = "index.md"
#: What each file of a run folder is (the folder's index.md).
FILES = {
    SETTINGS: "the run's settings (RunConfig); `cgda execute --resume FOLDER` needs nothing else",
    CHECKPOINT: "every batch asked and the values told, after every tell (data, never code); "
                "`--resume` continues from it",
    RESULT: "the result (RunResult, format 2): the best genome, its objective, the paper's D, the score "
            "with every measure over the human's and the verdict, why it stopped, provenance",
    "reference.npz": "the reference it was scored against (a Generalization, in the run's features)",
    "human.npz": "the held-out human repetition, the yardstick (a FeatureTrajectory), if the action has one",
    "executed.npz": "what the camera saw of the best genome's execution (a FeatureTrajectory)",
    "score.json": "how the score was set (path features, in place); `cgda score FOLDER` recomputes it",
    PLOTS[0]: "the best objective against evaluations, to the last evaluation (the paper's Fig. 4)",
    PLOTS[1]: "each feature against time: reference, execution, human repetition (the paper's Fig. 5)",
    VIDEO: "with --video: best.mp4, the best genome's episode at the camera's rate (--env camera_name=closeup "
           "for a close-up)",
    INPUTS: "for an action given as a file: copies of its spec, reference and held-out repetition",
    MILESTONES: "when the best execution first reached human level on every measure (episodes, seconds)",
}
#: What a run writes into its folder (besides checkpoint-part*.npz and
#: checkpoint-state*.npz): a fresh run never writes into a folder holding any of
#: these without a run.json, and --overwrite removes only these. INPUTS is the
#: folder of a run's copies of its inputs and the key of run.json's record of
#: them (config.INPUTS).
OUTPUTS = (*FILES, LEGACY_CHECKPOINT, INDEX, "error.txt")
#: run.json's record (under ``inputs``) of the sha256 of every file copied into INPUTS.
COPIES = "copies_sha256"
#: What cgda bench writes into a job's folder when the job fails.
BENCH_ERROR = "error.txt"


def settings_text(path: Path) -> str:
    """The text of a run.json (ConfigError when it cannot be read)."""
    return read_text(path, what="run.json", error=ConfigError)
