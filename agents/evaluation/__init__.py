"""The evaluation protocol: disjoint seed splits, fixed paired test suites, interval estimates.

**Seed splits** (:func:`split_seeds`). Every episode seed belongs to exactly one of three
disjoint integer ranges:

| split | seeds | used for |
| --- | --- | --- |
| ``train`` | [0, 2^29) | training envs (training seed s: s * 10,000 + i), tuning controllers |
| ``validation`` | [2^29, 2^30) | checkpoint selection (the same seeds at every percentile) |
| ``test`` | [2^30, 2^31 - 1) | the reported suites |

``split_seeds(split, n)`` is the first ``n`` seeds of a split (``start`` skips ahead); episodes
after the first in a training sub-environment come from its own generator, seeded from the
sub-environment's seed, so no test or validation episode is replayed in training.

**Suites** (:func:`suite_seeds`): ``tiny`` (2), ``small`` (10) and ``full`` (100) are prefixes of
one block of the test split; ``--seed k`` picks block k (seeds 2^30 + 1000 k + i), block 0 being
the reported one. Every agent and wind percentile plays the same seeds, so the episodes are
paired (same winds, same gust sequences). For every agent and percentile one
``TetherVectorEnv`` runs ``len(seeds)`` sub-environments, sub-environment i reset with
``seeds[i]``, until each has finished its first episode. By default with gusts (10 %
Ornstein-Uhlenbeck gusts on the mean Summer I wind); ``gusts=False`` gives the steady wind,
where every seed plays the same episode.

**Estimates** (:mod:`agents.stats`, after rliable): for every metric the mean and the IQM with
stratified-bootstrap 95 % intervals (strata: the training runs of an agent at one percentile;
for the row over all percentiles, percentiles x runs), Wilson intervals for the success and
break rates, and the probability of improvement over a baseline agent. The peak tension ratio
is summarised over the episodes that did not break (a breaking step reads above 1 and says
only that it broke: the break rate reports those), the time to goal over successful ones.

**Per-episode results** (the JSON's episodes, ``--episodes``) hold for the link count they
were made at: outcome rates agree between N = 3 and N = 20 (``agents.convergence``), but
which episodes of a close cell break can differ, and peak T/S at N = 3 reads a median 2.2 %
above N = 20's in the tension-limited controller's p90 launches (-0.9 to +4.5 % per episode).

**Agents with several training runs**: ``NAME=PATTERN[,PATTERN...]`` (glob patterns of policy
folders), a quoted glob, or several folders whose agent.json share the name and kind (final,
best, checkpoint) with different seeds are one entry, reported pooled and per run.

The modules, each importing only those above it: :mod:`~agents.evaluation.seeds` (splits,
suites), :mod:`~agents.evaluation.episodes` (playing a suite's episodes),
:mod:`~agents.evaluation.summary` (aggregates, intervals, comparisons),
:mod:`~agents.evaluation.names` (agent specs to entries), :mod:`~agents.evaluation.runner`
(:func:`evaluate`), :mod:`~agents.evaluation.report` (markdown tables),
:mod:`~agents.evaluation.writers` (JSON, CSV), :mod:`~agents.evaluation.plots` and
:mod:`~agents.evaluation.cli` (``scripts/evaluate.py``). Their public names are re-exported here.
"""

from agents.evaluation.cli import main
from agents.evaluation.episodes import EPISODE_KEYS, NUMERIC_KEYS, OUTCOMES, run_episodes
from agents.evaluation.names import GLOB_CHARS, AgentEntry, resolve_agents
from agents.evaluation.plots import PLOT_PANELS, plot
from agents.evaluation.report import (
    TABLE_HEAD,
    format_comparison,
    format_report,
    format_runs_table,
    format_scores,
    format_table,
    table_rows,
)
from agents.evaluation.runner import evaluate
from agents.evaluation.scores import REFERENCES, normalized_scores
from agents.evaluation.seeds import (
    DEFAULT_PERCENTILES,
    FALLBACK_PERCENTILES,
    SPLITS,
    SUITE_BLOCK,
    SUITES,
    TRAIN_SEED_BLOCK,
    VALIDATION_EPISODES,
    chosen_episodes,
    default_percentiles,
    split_seeds,
    suite_seeds,
    train_env_seed,
    validation_seeds,
)
from agents.evaluation.summary import INTERVAL_METRICS, METRICS, compare, summarise
from agents.evaluation.writers import SUMMARY_CSV_EXTRA, write_csv, write_json

__all__ = [
    "DEFAULT_PERCENTILES",
    "EPISODE_KEYS",
    "FALLBACK_PERCENTILES",
    "GLOB_CHARS",
    "INTERVAL_METRICS",
    "METRICS",
    "NUMERIC_KEYS",
    "OUTCOMES",
    "PLOT_PANELS",
    "REFERENCES",
    "SPLITS",
    "SUITES",
    "SUITE_BLOCK",
    "SUMMARY_CSV_EXTRA",
    "TABLE_HEAD",
    "TRAIN_SEED_BLOCK",
    "VALIDATION_EPISODES",
    "AgentEntry",
    "chosen_episodes",
    "compare",
    "default_percentiles",
    "evaluate",
    "format_comparison",
    "format_report",
    "format_runs_table",
    "format_scores",
    "format_table",
    "main",
    "normalized_scores",
    "plot",
    "resolve_agents",
    "run_episodes",
    "split_seeds",
    "suite_seeds",
    "summarise",
    "table_rows",
    "train_env_seed",
    "validation_seeds",
    "write_csv",
    "write_json",
]
