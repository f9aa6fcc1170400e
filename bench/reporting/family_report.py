"""The report's section on scene families: per family and method the success and collision-free rates
with Wilson intervals and the medians of the main metrics; paired comparisons of the stepwise method
(or the first method) against each other on the same instances; claims 1 and 2 judged over the family;
box plots of the distributions (``family_stats`` has the formulas)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from redbench.problem.instance_names import family_of  # noqa: E402
from redbench.reporting.document import Figure, Heading, Paragraph, Table  # noqa: E402
from redbench.reporting.family_stats import claim_rates, paired, wilson  # noqa: E402

# (column, header, scale to the shown unit, higher is better) for the paired comparisons and box plots
COMPARED = (("min_clearance_m", "min clearance [mm]", 1e3, True), ("max_tracking_error_m", "max error [mm]", 1e3,
                                                                      False))
DISTRIBUTIONS = (("max_tracking_error_m", "max tracking error [m]", True),
                 ("min_clearance_m", "min clearance [m]", False),
                 ("velocity_fluctuation", "velocity fluctuation [rad/s]", True),
                 ("median_step_s", "median step time [s]", True))


def family_cells(cells: pd.DataFrame) -> pd.DataFrame:
    """The cells of family instances, with a ``family`` column."""
    marked = cells.assign(family=cells.scene.map(family_of))
    return marked[marked.family != marked.scene]


def _rates_table(family: str, cells: pd.DataFrame) -> Table:
    rows = []
    for label, g in sorted(cells.groupby("label"), key=lambda kv: kv[0]):
        ok = g[g.status == "ok"]
        n = g.scene.nunique()
        success = wilson(int(ok.scene.nunique()), n)
        clear = wilson(int(((ok.min_clearance_m > 0) & (ok.collisions == 0)).sum()), n)
        med = ok[[c for c, *_ in DISTRIBUTIONS]].median()
        rows.append([label, str(n), str(success), str(clear), f"{med.max_tracking_error_m * 1e3:.3g}",
                     f"{med.min_clearance_m * 1e3:.3g}", f"{med.velocity_fluctuation:.3g}",
                     f"{med.median_step_s * 1e6:.3g}"])
    return Table(f"Family {family}: rates over its instances with 95 % Wilson intervals (a failed cell is neither a "
                 "success nor collision free); medians over the instances that finished ok",
                 ["method", "instances", "success", "collision free", "max error [mm]", "min clearance [mm]",
                  "velocity fluctuation [rad/s]", "median step [µs]"], rows)


def _paired_table(family: str, cells: pd.DataFrame) -> Table | None:
    labels = sorted(cells.label.unique())
    reference = "stepwise" if "stepwise" in labels else labels[0]
    rows = []
    for other in labels:
        if other == reference:
            continue
        for column, header, scale, higher in COMPARED:
            p = paired(cells, reference, other, column, higher)
            if not p.pairs:
                continue
            rows.append([f"{reference} vs {other}", header, str(p.pairs), str(p.wins), f"{p.sign_p:.2g}",
                         f"{p.median_difference * scale:.3g} [{p.low * scale:.3g}, {p.high * scale:.3g}]"])
    if not rows:
        return None
    return Table(f"Family {family}: paired comparisons on the same instances (both ok). Win: {reference} better "
                 "(larger clearance, smaller error), ties left out, with the Wilson interval and the two-sided sign "
                 "test's p; the median of the paired differences (first − second) with a 95 % bootstrap interval",
                 ["pair", "metric", "instances", "wins", "sign test p", "median difference"], rows)


def _claims_table(families: dict[str, pd.DataFrame], hand_made: dict[str, str]) -> Table | None:
    """Claims 1 and 2 over each family, beside their verdicts on the paper's hand-made scenes (``hand_made``:
    claim number → verdict, from the same run)."""
    rows = []
    for family, cells in families.items():
        if "stepwise" not in set(cells.label):
            continue
        rates = claim_rates(cells)
        rows.append([family, "1", "The stepwise method tracks the end point exactly (≤ 1e-12 m) at every sample.",
                     str(rates["1"]), hand_made.get("1", "not measured")])
        rows.append([family, "2", "The stepwise method keeps every link clear of the obstacles.", str(rates["2"]),
                     hand_made.get("2", "not measured")])
    if not rows:
        return None
    return Table("The paper's per-scene claims over each family: the share of instances on which they hold, with "
                 "95 % Wilson intervals (a failed cell counts against them), beside the verdict on the paper's "
                 "hand-made scenes (S1, S2, the window) in this run",
                 ["family", "#", "claim", "holds on", "hand-made scenes"], rows)


def distributions_figure(family: str, cells: pd.DataFrame, out: Path) -> Path | None:
    """Box plots over the instances, one box per method, of the main metrics."""
    ok = cells[cells.status == "ok"]
    if ok.empty:
        return None
    labels = sorted(ok.label.unique())
    fig, axes = plt.subplots(1, len(DISTRIBUTIONS), figsize=(4.2 * len(DISTRIBUTIONS), 4.5))
    for ax, (column, title, log) in zip(axes, DISTRIBUTIONS):
        data = [ok[ok.label == label][column].to_numpy(float) for label in labels]
        if log:
            data = [np.maximum(d, 1e-18) for d in data]
            ax.set_yscale("log")
        ax.boxplot(data, tick_labels=[label.replace(" ", "\n", 1) for label in labels], showfliers=True)
        ax.set_title(title)
        ax.tick_params(axis="x", labelrotation=60, labelsize=7)
    fig.suptitle(f"{family}: distributions over {ok.scene.nunique()} instances")
    fig.savefig(out, dpi=100, bbox_inches="tight")
    plt.close(fig)
    return out


def family_section(cells: pd.DataFrame, figdir: Path, summaries: dict | None = None,
                   hand_made: dict[str, str] | None = None) -> list:
    """The report blocks for every family in ``cells`` (empty if there is none); ``hand_made`` maps a
    claim's number to its verdict on the paper's scenes."""
    marked = family_cells(cells)
    if marked.empty:
        return []
    families = {f: g for f, g in sorted(marked.groupby("family"), key=lambda kv: kv[0])}
    blocks: list = [Heading("Scene families")]
    blocks.append(Paragraph("Each family's instances are drawn from its file (`robots/families/`), instance i a "
                            "deterministic function of the file, its seed and i (`redbench show FAMILY#i`); "
                            "invalid draws are rejected and redrawn."
                            + "".join(f" {f}: {s.rejected} of {s.rejected + s.instances} draws rejected."
                                      for f, s in (summaries or {}).items())))
    claims = _claims_table(families, hand_made or {})
    if claims:
        blocks.append(claims)
    for family, group in families.items():
        blocks.append(_rates_table(family, group))
        table = _paired_table(family, group)
        if table:
            blocks.append(table)
        figure = distributions_figure(family, group, figdir / f"family_{family}.png")
        if figure:
            blocks.append(Figure(figure, f"{family}: max tracking error, min clearance, velocity fluctuation and "
                                         "per-step time over the instances"))
    return blocks
