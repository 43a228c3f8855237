"""The paper's campaign: many independent designs on Dask, then every final network on the test set.

Run ``i`` uses the ``i``-th seed spawned from the campaign seed (:func:`sim.rng.spawn_seeds`), so a
run's result depends only on the configuration, the campaign seed and ``i`` — not on the number of
workers or on the order in which runs finish.  Each run writes its own directory
``DIR/runs/run_XXX/`` (see :mod:`design.pipeline`); ``result.json`` marks it complete, so a killed
campaign started again on the same directory keeps every finished run and only runs the rest.

Outputs in ``DIR``: ``campaign.json`` (configuration, seed, run seeds), ``runs.csv``/``runs.parquet``
(one row per run: seed, medians and quartiles of training and test error, success flags),
``trials.csv``/``trials.parquet`` (one row per run, set and trial: the error),
``figure4_training.png`` and ``figure4_testing.png`` (the paper's Figure 4), and ``summary.txt``.
"""

from __future__ import annotations

import json
import logging
import os
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from design.config import DesignConfig
from design.figures import figure4
from design.pipeline import design_run, load_result
from logs.atomic import atomic_write, atomic_write_text
from logs.errors import BNRoboticsError, ParameterError
from logs.jsonable import json_dumps
from sim.rng import spawn_seeds

__all__ = ["CampaignResult", "SchedulerError", "dask_client", "run_campaign", "summarise", "SUCCESS_ERROR", "GOOD_ERROR", "campaign_tables"]

log = logging.getLogger(__name__)

GOOD_ERROR = 0.11
"""The paper's threshold: 'three of which with a median error less than 0.11'."""
SUCCESS_ERROR = 0.25
"""A run is *successful* when its median training and test errors are both below this (assumed: the
paper's successful runs are well separated from the ≈ 0.5 'phototaxis only' ones)."""
PHOTOTAXIS_BAND = (0.4, 0.6)
"""A run 'only does phototaxis' when its median test error is in this band (assumed)."""


class SchedulerError(BNRoboticsError, OSError):
    """The Dask scheduler cannot be reached."""


@dataclass
class CampaignResult:
    """Tables and paths of a finished (or partly finished) campaign."""

    runs: pd.DataFrame
    trials: pd.DataFrame
    failed: dict[int, str]
    out: Path
    summary: str
    reused: int = 0
    """Finished runs found in the directory and kept (not computed again) by this invocation."""


def _run_one(config_dict: dict, seed: int, run_dir: str, run_id: int, record: bool) -> dict:
    """Worker task: one design run (importable, so Dask can pickle it)."""
    return design_run(DesignConfig.from_dict(config_dict), seed, run_dir, record=record, run_id=run_id)


def dask_client(scheduler: str | None, workers: int, *, dashboard: bool = False):
    """A Dask client and its cluster (None on an existing scheduler).

    On the scheduler at ``scheduler`` (a clear error within seconds if it is unreachable), else on a new
    LocalCluster of ``workers`` processes that listens on 127.0.0.1 only.  Its dashboard is served (on
    127.0.0.1, a free port) only when ``dashboard`` is true, which needs bokeh (the ``dashboard`` extra).
    The worker processes ignore SIGINT: Ctrl-C reaches this process alone, which stops the work and
    closes the cluster, instead of every worker printing a traceback.
    """
    import signal
    import threading

    from dask.distributed import Client, LocalCluster

    logging.getLogger("distributed").setLevel(logging.WARNING)  # dask's INFO chatter is not for users

    if scheduler:
        try:
            return Client(scheduler, timeout="5s"), None
        except (OSError, TimeoutError) as exc:
            raise SchedulerError(f"The 'scheduler' address {scheduler!r} cannot be reached: {exc}.") from None
    if dashboard:
        try:
            import bokeh  # noqa: F401
        except ImportError:
            raise ParameterError("The Dask dashboard needs bokeh: pip install 'bnrobotics[dashboard]' (or run without the dashboard).") from None
    # the scheduler always starts an HTTP server (health, metrics); "127.0.0.1:0": loopback only, a free port
    kwargs = dict(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                  dashboard_address="127.0.0.1:0", worker_dashboard_address=None,
                  scheduler_kwargs={"dashboard": bool(dashboard)}, silence_logs=logging.WARNING)
    main_thread = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main_thread else None  # inherited by the spawned workers
    try:
        cluster = LocalCluster(**kwargs)
    finally:
        if main_thread:
            signal.signal(signal.SIGINT, old)
    if dashboard:
        log.warning("Dask dashboard: %s", cluster.dashboard_link)
    return Client(cluster), cluster


def _check_campaign_file(out: Path, header: dict) -> None:
    p = out / "campaign.json"
    if p.exists():
        old = json.loads(p.read_text())
        for key in ("seed", "config"):
            if old.get(key) != header[key]:
                raise ParameterError(
                    f"The 'out' directory {str(out)!r} holds a campaign with a different {key}; "
                    "use another directory or the same settings to resume."
                )
        if old.get("runs", 0) > header["runs"]:
            header["runs"] = old["runs"]
    atomic_write_text(p, json_dumps(header, indent=1))


def run_campaign(
    config: DesignConfig,
    out: str | os.PathLike,
    *,
    runs: int = 30,
    seed: int = 0,
    workers: int = 2,
    scheduler: str | None = None,
    record: bool = True,
    progress: Callable[[int, dict | None], None] | None = None,
    dashboard: bool = False,
) -> CampaignResult:
    """Run (or resume) a campaign of ``runs`` designs into ``out``.

    Parameters
    ----------
    workers : int, default=2
        Dask LocalCluster worker processes; 0 runs everything in this process (no Dask).
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:8786``); overrides ``workers``.
    progress : callable, optional
        Called as ``progress(run_id, result_or_None)`` when a run finishes (None when it failed).
    dashboard : bool, default=False
        Serve the LocalCluster's Dask dashboard on 127.0.0.1 (needs bokeh); see :func:`dask_client`.
    """
    if not isinstance(runs, int) or runs < 1:
        raise ParameterError(f"The 'runs' parameter must be a positive int; got {runs!r}.")
    if not isinstance(workers, int) or workers < 0:
        raise ParameterError(f"The 'workers' parameter must be a non-negative int; got {workers!r}.")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = spawn_seeds(seed, runs)
    header = {"seed": int(seed), "runs": runs, "seeds": seeds, "config": config.to_dict()}
    _check_campaign_file(out, header)
    cfg = config.to_dict()
    todo = [i for i in range(runs) if load_result(out / "runs" / f"run_{i:03d}") is None]
    failed: dict[int, str] = {}
    if todo and workers == 0 and not scheduler:
        for i in todo:
            try:
                res = _run_one(cfg, seeds[i], str(out / "runs" / f"run_{i:03d}"), i, record)
            except (KeyboardInterrupt, BNRoboticsError):
                raise
            except Exception as exc:  # as on Dask: report the run as failed, keep the others
                failed[i] = f"{type(exc).__name__}: {exc}"
                log.error("run %d failed: %s", i, failed[i])
                res = None
            if progress:
                progress(i, res)
    elif todo:
        from dask.distributed import as_completed

        client, cluster = dask_client(scheduler, workers, dashboard=dashboard)
        try:
            futures = {
                client.submit(_run_one, cfg, seeds[i], str(out / "runs" / f"run_{i:03d}"), i, record, key=f"bnrobot-run-{seed}-{i}", retries=1, pure=False): i
                for i in todo
            }
            for fut in as_completed(futures):
                i = futures[fut]
                try:
                    res = fut.result()
                except KeyboardInterrupt:
                    raise
                except Exception as exc:  # a worker died twice or the run raised: report, keep the others
                    failed[i] = f"{type(exc).__name__}: {exc}"
                    log.error("run %d failed: %s", i, failed[i])
                    res = None
                if progress:
                    progress(i, res)
        finally:
            client.close()
            if cluster is not None:
                cluster.close()
    result = summarise(out, runs, failed)
    result.reused = runs - len(todo)
    return result


def campaign_tables(out: str | os.PathLike, runs: int) -> tuple[pd.DataFrame, pd.DataFrame]:
    """The per-run and per-trial tables of the finished runs in ``out``."""
    out = Path(out)
    rows, trows = [], []
    for i in range(runs):
        res = load_result(out / "runs" / f"run_{i:03d}")
        if res is None:
            continue
        tr, te = np.asarray(res["train_errors"]), np.asarray(res["test_errors"])
        row = {"run": i, "seed": res["seed"], "train_mean": tr.mean(), "train_median": np.median(tr),
               "train_q1": np.quantile(tr, 0.25), "train_q3": np.quantile(tr, 0.75)}
        if te.size:
            row.update({"test_mean": te.mean(), "test_median": np.median(te), "test_q1": np.quantile(te, 0.25), "test_q3": np.quantile(te, 0.75)})
        else:
            row.update({"test_mean": np.nan, "test_median": np.nan, "test_q1": np.nan, "test_q3": np.nan})
        med_test = row["test_median"] if te.size else row["train_median"]
        row["success"] = bool(row["train_median"] < SUCCESS_ERROR and med_test < SUCCESS_ERROR)
        row["good"] = bool(med_test < GOOD_ERROR)
        row["phototaxis_only"] = bool(PHOTOTAXIS_BAND[0] <= med_test <= PHOTOTAXIS_BAND[1])
        row["seconds"] = res.get("seconds")
        row["saved_fraction"] = res.get("saved_fraction")
        rows.append(row)
        trows += [{"run": i, "seed": res["seed"], "set": "train", "trial": j, "error": e} for j, e in enumerate(tr)]
        trows += [{"run": i, "seed": res["seed"], "set": "test", "trial": j, "error": e} for j, e in enumerate(te)]
    cols = ["run", "seed", "train_mean", "train_median", "train_q1", "train_q3", "test_mean", "test_median", "test_q1",
            "test_q3", "success", "good", "phototaxis_only", "seconds", "saved_fraction"]
    return pd.DataFrame(rows, columns=cols), pd.DataFrame(trows, columns=["run", "seed", "set", "trial", "error"])


def _write_table(df: pd.DataFrame, base: Path) -> None:
    with atomic_write(base.with_suffix(".csv"), "w") as f:
        df.to_csv(f, index=False)
    with atomic_write(base.with_suffix(".parquet"), "wb") as f:
        df.to_parquet(f, index=False)


def summarise(out: str | os.PathLike, runs: int, failed: dict[int, str] | None = None) -> CampaignResult:
    """Write the tables, Figure 4 and the summary of the finished runs in ``out``."""
    out = Path(out)
    failed = failed or {}
    runs_df, trials_df = campaign_tables(out, runs)
    _write_table(runs_df, out / "runs")
    _write_table(trials_df, out / "trials")
    if len(runs_df):
        figure4(trials_df, runs_df, out, threshold=GOOD_ERROR)
    n = len(runs_df)
    lines = [
        f"campaign in {out}: {n}/{runs} runs finished" + (f", {len(failed)} failed ({sorted(failed)})" if failed else ""),
    ]
    if n:
        lines += [
            f"successful (median training and test error < {SUCCESS_ERROR}): {int(runs_df['success'].sum())}/{n}   [paper: 4/30]",
            f"median test error < {GOOD_ERROR}: {int(runs_df['good'].sum())}/{n}   [paper: 3/30]",
            f"phototaxis only (median test error in {list(PHOTOTAXIS_BAND)}): {int(runs_df['phototaxis_only'].sum())}/{n}   [paper: the other runs, E ≈ 0.5]",
            f"best run: {int(runs_df.loc[runs_df['test_median'].fillna(runs_df['train_median']).idxmin(), 'run'])} "
            f"(median test error {runs_df['test_median'].min():.3f})",
        ]
    text = "\n".join(lines)
    atomic_write_text(out / "summary.txt", text + "\n")
    return CampaignResult(runs_df, trials_df, failed, out, text)
