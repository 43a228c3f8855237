"""Static figures of a campaign (matplotlib, Agg backend): the paper's Figure 4."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pandas as pd

from logs.atomic import atomic_write

__all__ = ["figure4"]


def figure4(trials: pd.DataFrame, runs: pd.DataFrame, out_dir: str | os.PathLike, *, threshold: float = 0.11) -> list[Path]:
    """The paper's Figure 4: boxplots of training and test errors per run, ordered by median training error.

    Parameters
    ----------
    trials : DataFrame with columns run, set ('train' | 'test'), error
    runs : DataFrame with columns run, train_median
    out_dir : directory for ``figure4_training.png`` and ``figure4_testing.png``

    Returns
    -------
    list of Path
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    order = runs.sort_values(["train_median", "run"])["run"].tolist()
    paths = []
    for which, title, name in (("train", "Training", "figure4_training.png"), ("test", "Testing", "figure4_testing.png")):
        sub = trials[trials["set"] == which]
        data = [sub.loc[sub["run"] == r, "error"].to_numpy() for r in order]
        fig, ax = plt.subplots(figsize=(max(6, 0.32 * len(order) + 2), 3.6), dpi=120)
        if any(d.size for d in data):
            ax.boxplot([d if d.size else np.array([np.nan]) for d in data], tick_labels=[str(r) for r in order],
                       medianprops={"color": "black", "linewidth": 2}, flierprops={"markersize": 3})
        ax.axhline(threshold, color="tab:red", linestyle=":", linewidth=1, label=f"E = {threshold}")
        ax.axhline(0.5, color="tab:gray", linestyle="--", linewidth=0.8, label="phototaxis only (E ≈ 0.5)")
        ax.set_ylim(0, 1)
        ax.set_xlabel("run (ordered by median training error)")
        ax.set_ylabel("error E")
        ax.set_title(f"{title}: {len(order)} runs")
        ax.legend(loc="upper left", fontsize=7)
        ax.tick_params(axis="x", labelsize=7)
        fig.tight_layout()
        path = Path(out_dir) / name
        with atomic_write(path, "wb") as f:
            fig.savefig(f, format="png")
        plt.close(fig)
        paths.append(path)
    return paths
