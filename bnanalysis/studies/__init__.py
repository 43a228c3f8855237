"""Studies of the error landscape and comparisons of designed networks (issue 6).

The modules, one concept each:

* :mod:`bnanalysis.studies.trialsets` -- the trials a study evaluates on (the design's last-phase
  training set and its test set) and the configuration recorded beside a network;
* :mod:`bnanalysis.studies.neighbourhood` -- the exact one-flip neighbourhood of a network
  (:func:`one_flip_neighbourhood`), its readable reference and its benchmark;
* :mod:`bnanalysis.studies.random_walks` -- random and neutral walks over the one-flip landscape,
  autocorrelation and correlation length;
* :mod:`bnanalysis.studies.walk_study` -- many walks over many networks on Dask, resumable;
* :mod:`bnanalysis.studies.diagnostics` -- error curves, run lengths and neutral moves of a campaign's searches;
* :mod:`bnanalysis.studies.comparison` -- per-network and pairwise comparison, fitness-distance correlation;
* :mod:`bnanalysis.studies.methods` -- search variants compared on an equal budget by success rate;
* :mod:`bnanalysis.studies.figures` -- the PNG figures of all of the above;
* :mod:`bnanalysis.cli.studies` (in the command-line package) -- the ``bnrobot landscape``, ``compare`` and ``methods`` commands.
"""

from bnanalysis.studies.comparison import (
    Comparison,
    Subject,
    behaviour_key,
    compare_networks,
    fitness_distance,
    function_distance,
    influence,
    jaccard,
    load_subjects,
    network_table,
    pairwise_table,
    table_hamming,
    trajectory_distance,
    write_comparison,
)
from bnanalysis.studies.diagnostics import SearchDiagnostics, campaign_runs, move_kinds, run_lengths, search_diagnostics, write_search_diagnostics
from bnanalysis.studies.methods import VARIANTS, MethodComparison, compare_methods, method_table, reduced_config
from bnanalysis.studies.neighbourhood import (
    NEUTRAL_TOLERANCE,
    Neighbourhood,
    bench_neighbourhood,
    one_flip_neighbourhood,
    reference_neighbourhood,
    write_neighbourhood,
)
from bnanalysis.studies.regimes import (
    REGIMES,
    RegimeStudy,
    annealed_slope,
    critical_bias,
    derrida_slope,
    regime_of,
    regime_tables,
    run_regimes,
)
from bnanalysis.studies.random_walks import (
    AdditiveFlipLandscape,
    FlipLandscape,
    NetworkFlipLandscape,
    NeutralWalk,
    RandomWalk,
    autocorrelation,
    correlation_length,
    neutral_walk,
    random_walk,
)
from bnanalysis.studies.trialsets import StudySets, config_beside, fit_config, load_study_network, study_config, study_sets
from bnanalysis.studies.walk_study import WalkStudy, walk_seeds, walk_study, walk_tables

__all__ = [
    "REGIMES",
    "RegimeStudy",
    "annealed_slope",
    "critical_bias",
    "derrida_slope",
    "regime_of",
    "regime_tables",
    "run_regimes",
    "AdditiveFlipLandscape",
    "Comparison",
    "FlipLandscape",
    "MethodComparison",
    "NEUTRAL_TOLERANCE",
    "Neighbourhood",
    "NetworkFlipLandscape",
    "NeutralWalk",
    "RandomWalk",
    "SearchDiagnostics",
    "StudySets",
    "Subject",
    "VARIANTS",
    "WalkStudy",
    "autocorrelation",
    "behaviour_key",
    "bench_neighbourhood",
    "campaign_runs",
    "compare_methods",
    "compare_networks",
    "config_beside",
    "correlation_length",
    "fit_config",
    "fitness_distance",
    "function_distance",
    "influence",
    "jaccard",
    "load_study_network",
    "load_subjects",
    "method_table",
    "move_kinds",
    "network_table",
    "neutral_walk",
    "one_flip_neighbourhood",
    "pairwise_table",
    "random_walk",
    "reduced_config",
    "reference_neighbourhood",
    "run_lengths",
    "search_diagnostics",
    "study_config",
    "study_sets",
    "table_hamming",
    "trajectory_distance",
    "walk_seeds",
    "walk_study",
    "walk_tables",
    "write_comparison",
    "write_neighbourhood",
    "write_search_diagnostics",
]
