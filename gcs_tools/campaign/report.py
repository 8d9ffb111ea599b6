"""``f16-gcs report CAMPAIGN_DIR``: pass rates, envelope maps, sensitivities, worst cases.

Writes ``CAMPAIGN_DIR/report/``: ``summary.md``, ``summary.json`` and PNG figures.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from gcs_tools.campaign.store import PARAM_PREFIX, read_rows

Z95 = 1.959963984540054  #: two-sided 95 % normal quantile
RMS = ("e1_rms_deg.alpha", "e1_rms_deg.beta", "e1_rms_deg.phi")


def wilson_interval(passed: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a pass rate ``passed / n`` (0, 1 if ``n`` is 0)."""
    if n == 0:
        return 0.0, 1.0
    p = passed / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, centre - half), min(1.0, centre + half)


def mcnemar_exact_p(only_first: int, only_second: int) -> float:
    """Two-sided exact McNemar p-value of paired pass/fail outcomes.

    Only the discordant pairs count: under the null hypothesis (both controllers pass
    equally often) each of the ``n = only_first + only_second`` discordant pairs falls to
    either side with probability 1/2, so the smaller count is binomial (n, 1/2); the
    p-value is twice its lower tail, at most 1 (1 when there is no discordant pair).
    """
    n, k = only_first + only_second, min(only_first, only_second)
    tail = sum(math.comb(n, i) for i in range(k + 1)) / 2.0**n
    return min(1.0, 2.0 * tail)


def _pass_rates(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out = {}
    for key in sorted({(r["phase"], r["controller"]) for r in rows}):
        group = [r for r in rows if (r["phase"], r["controller"]) == key]
        k = sum(bool(r["passed"]) for r in group)
        low, high = wilson_interval(k, len(group))
        out[f"{key[0]}/{key[1]}"] = {
            "runs": len(group),
            "passed": k,
            "rate": k / len(group),
            "wilson95": [low, high],
            "diverged": sum(bool(r["diverged"]) for r in group),
            "errors": sum(r["status"] == "error" for r in group),
        }
    return out


def _plt() -> Any:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _envelope_map(rows: list[dict[str, Any]], out: Path) -> str | None:
    xs, ys = PARAM_PREFIX + "scenario.airspeed_m_s", PARAM_PREFIX + "scenario.altitude_m"
    if not rows or rows[0].get(xs) is None or rows[0].get(ys) is None:
        return None
    plt = _plt()
    controllers = sorted({r["controller"] for r in rows})
    fig, axes = plt.subplots(
        1, len(controllers), figsize=(5 * len(controllers), 4.4), squeeze=False
    )
    for ax, c in zip(axes[0], controllers, strict=True):
        group = [r for r in rows if r["controller"] == c]
        x = np.array([r[xs] for r in group])
        y = np.array([r[ys] for r in group]) / 1000.0
        rms = np.array([r["e1_rms_deg.alpha"] or np.nan for r in group])
        ok = np.array([bool(r["passed"]) for r in group])
        lost = np.array([r["status"] in ("diverged", "error") for r in group])
        failed = ~ok & ~lost
        sc = ax.scatter(x[ok], y[ok], c=rms[ok], cmap="viridis", marker="o", s=60)
        ax.scatter(x[failed], y[failed], c="orange", marker="s", s=40, label="fails a bound")
        ax.scatter(x[lost], y[lost], c="red", marker="x", s=60, label="diverged/error")
        if ok.any():
            fig.colorbar(sc, ax=ax, label="alpha RMS, deg")
        ax.set(title=c, xlabel="airspeed, m/s", ylabel="altitude, km")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=2, fontsize=7)
    fig.tight_layout()
    name = "envelope.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def _sensitivity(rows: list[dict[str, Any]], params: list[str], out: Path) -> str | None:
    if not params or not rows:
        return None
    plt = _plt()
    fig, axes = plt.subplots(
        len(RMS), len(params), figsize=(3.2 * len(params), 2.6 * len(RMS)), squeeze=False
    )
    for c in sorted({r["controller"] for r in rows}):
        group = [r for r in rows if r["controller"] == c]
        for i, metric in enumerate(RMS):
            for j, p in enumerate(params):
                x = [r[PARAM_PREFIX + p] for r in group]
                y = [r[metric] if r[metric] is not None else np.nan for r in group]
                axes[i][j].plot(x, y, ".", label=c, alpha=0.6)
                axes[i][j].set(
                    xlabel=p if i == len(RMS) - 1 else "", ylabel=metric if j == 0 else ""
                )
    axes[0][0].legend(fontsize=7)
    fig.tight_layout()
    name = "sensitivity.png"
    fig.savefig(out / name, dpi=90)
    plt.close(fig)
    return name


def _paired(rows: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for phase in sorted({r["phase"] for r in rows} - {"train"}):  # train: many candidates
        by = {}
        for r in rows:
            if r["phase"] == phase:
                by[(r["controller"], r["sample_index"])] = r
        common = sorted(i for c, i in by if c == "tsmc" and ("baseline", i) in by)
        if not common:
            continue
        entry: dict[str, Any] = {"pairs": len(common)}
        tsmc_ok = [bool(by[("tsmc", i)]["passed"]) for i in common]
        base_ok = [bool(by[("baseline", i)]["passed"]) for i in common]
        entry["outcomes"] = {
            "both_pass": sum(a and b for a, b in zip(tsmc_ok, base_ok, strict=True)),
            "tsmc_only": sum(a and not b for a, b in zip(tsmc_ok, base_ok, strict=True)),
            "baseline_only": sum(b and not a for a, b in zip(tsmc_ok, base_ok, strict=True)),
            "neither": sum(not a and not b for a, b in zip(tsmc_ok, base_ok, strict=True)),
            "tsmc_diverged": sum(bool(by[("tsmc", i)]["diverged"]) for i in common),
            "baseline_diverged": sum(bool(by[("baseline", i)]["diverged"]) for i in common),
        }
        o = entry["outcomes"]
        o["mcnemar_exact_p"] = mcnemar_exact_p(o["tsmc_only"], o["baseline_only"])
        for metric in RMS:
            d = np.array(
                [
                    (by[("tsmc", i)][metric] or np.nan) - (by[("baseline", i)][metric] or np.nan)
                    for i in common
                ]
            )
            d = d[np.isfinite(d)]
            std = float(d.std(ddof=1)) if len(d) > 1 else 0.0
            half = Z95 * std / math.sqrt(len(d)) if len(d) else 0.0
            entry[metric] = (
                {
                    "mean_tsmc_minus_baseline": float(d.mean()),
                    "std": std,
                    "mean_ci95": [float(d.mean()) - half, float(d.mean()) + half],
                    "median": float(np.median(d)),
                    "tsmc_better_fraction": float((d < 0).mean()),
                    "pairs_both_finite": int(len(d)),
                }
                if len(d)
                else None
            )
        out[phase] = entry
    return out


def _convergence(meta: dict[str, Any], out: Path) -> str | None:
    summary = meta.get("summary", {})
    series = []
    if summary.get("kind") == "search":
        series = [("worst-case search", summary.get("convergence", []))]
    elif summary.get("kind") == "tuning":
        series = [
            (f"tuning {c}", v.get("convergence", []))
            for c, v in summary.get("controllers", {}).items()
        ]
    if not any(s for _, s in series):
        return None
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5, 3.5))
    for label, hist in series:
        ax.plot([h["generation"] for h in hist], [h["best"] for h in hist], "o-", label=label)
    ax.set(xlabel="generation", ylabel="best objective")
    ax.legend()
    fig.tight_layout()
    name = "convergence.png"
    fig.savefig(out / name, dpi=110)
    plt.close(fig)
    return name


def write_campaign_report(
    folder: Path, out: Path | None = None, worst_n: int = 10
) -> dict[str, Any]:
    """Write the report of a campaign folder; its JSON summary.

    The worst cases are the ``worst_n`` worst rows of each controller: errors, then
    divergences (the soonest first), then by the objective (or alpha RMS).
    """
    out = out or folder / "report"
    out.mkdir(parents=True, exist_ok=True)
    meta = json.loads((folder / "campaign.json").read_text())
    rows = [r for _, r in sorted(read_rows(folder).items())]
    params = sorted(
        {
            k[len(PARAM_PREFIX) :]
            for r in rows
            for k, v in r.items()
            if k.startswith(PARAM_PREFIX) and v is not None
        }
    )
    varying = [p for p in params if len({r.get(PARAM_PREFIX + p) for r in rows}) > 1]
    key = "objective" if any(r["objective"] is not None for r in rows) else "e1_rms_deg.alpha"

    def badness(r: dict[str, Any]) -> tuple[float, float]:
        if r["status"] == "error":
            return (math.inf, math.inf)
        if r["status"] == "diverged":  # the sooner, the worse
            return (math.inf, -float(r["divergence_s"] or 0.0))
        return (float(r[key]), 0.0) if r[key] is not None else (math.inf, math.inf)

    worst = [
        r
        for c in sorted({r["controller"] for r in rows})
        for r in sorted((r for r in rows if r["controller"] == c), key=badness, reverse=True)[
            :worst_n
        ]
    ]
    figures = {
        "envelope": _envelope_map(rows, out),
        "sensitivity": _sensitivity(rows, varying, out),
        "convergence": _convergence(meta, out),
    }
    summary = {
        "campaign": meta.get("name"),
        "kind": meta.get("kind"),
        "version": meta.get("version"),
        "rows": len(rows),
        "pass_rates": _pass_rates(rows),
        "worst_by": key,
        "worst": [
            {
                "row": r["row"],
                "controller": r["controller"],
                "phase": r["phase"],
                "status": r["status"],
                key: r[key],
                "divergence_s": r["divergence_s"],
                "params": {p: r.get(PARAM_PREFIX + p) for p in varying},
                "refly": f"f16-sitl offline --from-campaign {folder} --row {r['row']}",
                "refly_sitl": f"f16-sitl run --from-campaign {folder} --row {r['row']}",
            }
            for r in worst
        ],
        "paired": _paired(rows),
        "search": meta.get("summary"),
        "figures": {k: v for k, v in figures.items() if v},
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n")
    (out / "summary.md").write_text(_markdown(summary))
    return summary


def _number(value: Any) -> str:
    if value is None:
        return "–"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _markdown(s: dict[str, Any]) -> str:
    lines = [f"# Campaign {s['campaign']} ({s['kind']}, {s['rows']} runs, {s['version']})", ""]
    lines += [
        "## Pass rate",
        "",
        "| phase/controller | runs | passed | rate | 95 % Wilson | diverged | errors |",
    ]
    lines += ["|---|---|---|---|---|---|---|"]
    for k, v in s["pass_rates"].items():
        lo, hi = v["wilson95"]
        lines.append(
            f"| {k} | {v['runs']} | {v['passed']} | {v['rate']:.3f} | {lo:.3f}–{hi:.3f} "
            f"| {v['diverged']} | {v['errors']} |"
        )
    names = list(s["worst"][0]["params"]) if s["worst"] else []
    lines += [
        "",
        f"## Worst cases per controller (by {s['worst_by']}; divergences first, the soonest first)",
        "",
        "| row | controller | status | "
        + "".join(f"{n} | " for n in names)
        + f"{s['worst_by']} | diverged at, s | re-fly |",
    ]
    lines += ["|---" * (6 + len(names)) + "|"]
    for w in s["worst"]:
        values = "".join(f"{_number(w['params'][n])} | " for n in names)
        lines.append(
            f"| {w['row']} | {w['controller']} | {w['status']} | {values}"
            f"{_number(w[s['worst_by']])} | {_number(w['divergence_s'])} | `{w['refly']}` |"
        )
    if s["worst"]:
        lines += ["", "`f16-sitl run --from-campaign DIR --row N` flies a row in the SITL pair."]
    if s["paired"]:
        lines += ["", "## TSMC minus baseline on the same samples (RMS, deg)", ""]
        for phase, entry in s["paired"].items():
            o = entry["outcomes"]
            lines.append(
                f"- {phase} ({entry['pairs']} pairs): both pass {o['both_pass']}, TSMC only "
                f"{o['tsmc_only']}, baseline only {o['baseline_only']}, neither {o['neither']}; "
                f"diverged: TSMC {o['tsmc_diverged']}, baseline {o['baseline_diverged']} "
                "(a diverged run's RMS is over the time it flew); McNemar's exact test of the "
                f"{o['tsmc_only'] + o['baseline_only']} discordant pairs: "
                f"p = {o['mcnemar_exact_p']:.3g}"
            )
            for metric in RMS:
                e = entry.get(metric)
                if e:
                    lo, hi = e["mean_ci95"]
                    lines.append(
                        f"  - {metric}: mean {e['mean_tsmc_minus_baseline']:+.3f} ± {e['std']:.3f} "
                        f"(sd; mean's 95 % CI {lo:+.3f} to {hi:+.3f}, median "
                        f"{e['median']:+.3f}; TSMC lower in "
                        f"{100 * e['tsmc_better_fraction']:.0f} % of "
                        f"{e['pairs_both_finite']} pairs)"
                    )
    search = s.get("search") or {}
    if search.get("kind") == "search" and "monte_carlo" in search:
        mc = search["monte_carlo"]
        lines += [
            "",
            "## Search against Monte Carlo (same number of runs)",
            "",
            f"- search worst objective {search['worst']['objective']:.4g} "
            f"(row {search['worst']['row']}), "
            f"Monte Carlo worst {mc['worst']['objective']:.4g} (row {mc['worst']['row']}) over "
            f"{mc['runs']} runs: the search "
            f"{'finds' if mc['search_finds_worse'] else 'does not find'} "
            "a worse case.",
        ]
    if search.get("kind") == "tuning":
        lines += ["", "## Fair tuning", ""]
        for c, v in search["controllers"].items():
            lines.append(
                f"- {c}: gains {v['gains']} ({v['runs']} training runs); held-out mean cost "
                f"shared {v['test_shared']['mean_cost']:.4g} -> "
                f"tuned {v['test_tuned']['mean_cost']:.4g}, pass rate "
                f"{v['test_shared']['pass_rate']:.3f} -> {v['test_tuned']['pass_rate']:.3f}"
            )
    lines += ["", "## Figures", ""]
    lines += [f"![{k}]({v})" for k, v in s["figures"].items()]
    return "\n".join(lines) + "\n"
