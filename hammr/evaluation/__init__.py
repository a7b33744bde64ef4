"""Many episodes through the whole pipeline on the simulated tasks: success rates and times.

Each episode takes one of the task's own instructions (rotating through its phrasings), plans it
with the rule-based Planner, approves it with the explicit benchmark approver (which names itself
in the audit log), and runs Sensing, Perception and Motion. No agent sees ground truth; the
simulator's success check scores the episode.

The one runner: in this process, ``workers`` processes or on Ray, every episode determined by its
seed; one JSONL line per finished episode; resume; Ctrl-C keeps what finished.

``hammr eval --episodes 15 --seed 0 [--workers N | --ray [ADDRESS]] [--jsonl F [--resume]]
[--json F] [--csv F] [--plot F.png] [--videos DIR]`` (or ``python -m hammr.evaluation``).

Modules: :mod:`~hammr.evaluation.records` (spec and record), :mod:`~hammr.evaluation.episode`
(one episode), :mod:`~hammr.evaluation.executors` (process, workers, Ray),
:mod:`~hammr.evaluation.specs` (which episodes), :mod:`~hammr.evaluation.journal` (JSONL,
resume: chained, keyed), :mod:`~hammr.evaluation.validate` (what a journal line must be),
:mod:`~hammr.evaluation.runner` (evaluate),
:mod:`~hammr.evaluation.summary` (tables), :mod:`~hammr.evaluation.plot` (chart),
:mod:`~hammr.evaluation.reference` (the paper's figures), :mod:`~hammr.evaluation.cli`.
"""

from __future__ import annotations

from hammr.evaluation.cli import main
from hammr.evaluation.records import EpisodeRecord, EpisodeSpec
from hammr.evaluation.runner import EvaluationInterrupted, evaluate, plan_episodes
from hammr.evaluation.summary import format_table, layouts_kept, summarize

__all__ = [
    "EpisodeRecord",
    "EpisodeSpec",
    "EvaluationInterrupted",
    "evaluate",
    "format_table",
    "layouts_kept",
    "main",
    "plan_episodes",
    "summarize",
]
