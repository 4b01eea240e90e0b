"""The report of a campaign's results (scripts/campaign.py): a Markdown file and a PNG beside the
Parquet file, or in --out.

What it shows: how many runs ended how (ok, diverged, timeout, crashed, error), the fraction the
controller held (ran to the end, not diverged, the campaign's [report] metric below its
`held_below`), the metric against each swept axis, a heat map of the worst metric over two axes
(the campaign's [report] heatmap, default its first two axes), the worst runs with their
parameters and the command that replays each alone, and every failed run with its error.

Usage: .venv/bin/python scripts/campaign_report.py RESULTS.parquet [--out DIR] [--write-docs]
--write-docs also puts the report into docs/campaigns.md and its plot into docs/campaign_NAME.png.
"""
import argparse
import shlex
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign import FAILED, ROOT, axes, read  # noqa: E402

DEFAULT_METRIC = "max"   # the largest tracking error in control
WORST = 10


def settings(campaign):
    """(metric, held_below or None, heat-map axes) of a campaign's [report] table."""
    r = campaign.get("report", {})
    ax = axes(campaign)
    return r.get("metric", DEFAULT_METRIC), r.get("held_below"), r.get("heatmap", ax[:2])


def held(row, metric, bound):
    """Whether the controller held the arm in `row`: ran to the end, not diverged, metric below `bound`."""
    if row["status"] != "ok":
        return False
    v = row.get(metric)
    return bound is None or (v is not None and np.isfinite(v) and v < bound)


def _value(v):
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def _metric(v):
    return "" if v is None or not np.isfinite(v) else f"{v:.4g}"


def _display(path):
    try:
        return str(Path(path).resolve().relative_to(ROOT))
    except ValueError:
        return str(path)


def report(results, out=None):
    """Write NAME.md and NAME.png for the results file `results`; returns the Markdown."""
    rows, campaign = read(results)
    results = Path(results)
    out = Path(out) if out else results.parent
    out.mkdir(parents=True, exist_ok=True)
    name = campaign.get("name", results.stem)
    metric, bound, heat = settings(campaign)
    swept = axes(campaign)
    n = len(rows)
    status = {s: sum(r["status"] == s for r in rows) for s in ("ok", "diverged", *FAILED)}
    n_held = sum(held(r, metric, bound) for r in rows)
    criterion = "ran to the end without diverging" + (f" with `{metric}` below {bound:g}" if bound is not None else "")
    lines = [f"# Campaign `{name}`", "",
             f"Results: `{_display(results)}`; campaign file `{_display(campaign.get('_file', '?'))}`.", "",
             f"{n} runs: " + ", ".join(f"{k} {v}" for k, v in status.items()) + ".",
             f"Held: **{n_held} of {n}** ({100 * n_held / max(n, 1):.1f} %): {criterion}.", ""]
    png = out / f"{name}.png"
    if _plot(rows, swept, heat, metric, bound, png, name):
        lines += [f"![{name}]({png.name})", ""]
    for axis in swept:
        lines += [f"## `{metric}` against `{axis}`", "", "| value | runs | held | median | worst |", "|---|---|---|---|---|"]
        for v in sorted({r.get(axis) for r in rows}, key=lambda x: (x is None, x)):
            sel = [r for r in rows if r.get(axis) == v]
            vals = np.array([r.get(metric) if r.get(metric) is not None else np.nan for r in sel], float)
            finite = vals[np.isfinite(vals)]
            lines.append(f"| {_value(v)} | {len(sel)} | {sum(held(r, metric, bound) for r in sel)} "
                         f"| {_metric(np.median(finite)) if finite.size else ''} | {_metric(finite.max()) if finite.size else ''} |")
        lines.append("")
    replay = shlex.join([".venv/bin/python", "scripts/campaign.py", "replay", _display(campaign.get("_file", "CAMPAIGN"))])
    worst = sorted((r for r in rows if r["status"] not in FAILED), key=_badness(metric), reverse=True)[:WORST]
    lines += [f"## The {len(worst)} worst runs by `{metric}`", "", f"Replay one alone: `{replay} RUN_ID`.", "",
              "| run | status | " + " | ".join(f"`{a}`" for a in swept) + f" | `{metric}` |",
              "|---|---|" + "---|" * len(swept) + "---|"]
    lines += [f"| {r['run_id']} | {r['status']} | " + " | ".join(_value(r.get(a)) for a in swept)
              + f" | {_metric(r.get(metric))} |" for r in worst]
    failed = [r for r in rows if r["status"] in FAILED]
    if failed:
        lines += ["", f"## The {len(failed)} failed runs", "", "| run | status | error |", "|---|---|---|"]
        lines += [f"| {r['run_id']} | {r['status']} | {str(r.get('error')).replace('|', '/')} |" for r in failed]
    text = "\n".join(lines) + "\n"
    (out / f"{name}.md").write_text(text)
    print(f"wrote {out / f'{name}.md'}" + (f" and {png}" if png.exists() else ""))
    return text


def _badness(metric):
    """Sort key: diverged runs first, then by the metric (NaN last)."""
    def key(r):
        v = r.get(metric)
        return (r["status"] == "diverged", v if v is not None and np.isfinite(v) else -np.inf)
    return key


def _plot(rows, swept, heat, metric, bound, path, name):
    """The metric against each axis (one panel per axis; diverged runs as crosses at the top) and
    the heat map of the worst metric over the other axes; False when there is nothing to plot."""
    done = [r for r in rows if r["status"] in ("ok", "diverged")]
    if not done or not swept:
        return False
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    heat = heat if len(heat) == 2 and all(h in swept for h in heat) else None
    panels = len(swept) + (1 if heat else 0)
    cols = min(panels, 3)
    fig, axs = plt.subplots((panels + cols - 1) // cols, cols, figsize=(4.6 * cols, 3.6 * ((panels + cols - 1) // cols)),
                            squeeze=False)
    vals = np.array([r.get(metric) if r.get(metric) is not None else np.nan for r in done], float)
    finite = np.isfinite(vals) & np.array([r["status"] == "ok" for r in done])
    top = np.nanmax(vals[finite]) * 3 if finite.any() else 1.0
    rng = np.random.default_rng(0)
    for ax, axis in zip(axs.flat, swept):
        levels = sorted({r.get(axis) for r in done}, key=lambda x: (x is None, x))
        numeric = all(isinstance(v, (int, float)) for v in levels)
        pos = {v: (v if numeric else i) for i, v in enumerate(levels)}
        at = np.array([pos[r.get(axis)] for r in done], float)
        x = at + rng.uniform(-1, 1, len(at)) * (np.ptp(at) or 1.0) * 0.015   # jittered, to see the runs
        ax.scatter(x[finite], vals[finite], s=10, alpha=0.6, label="ran")
        if (~finite).any():
            ax.scatter(x[~finite], np.full((~finite).sum(), top), marker="x", color="C3", label="diverged")
        # the median of every run with a value, as the tables below (diverged runs included)
        valued = np.isfinite(vals)
        med = [np.median(vals[valued & (at == pos[v])]) if np.any(valued & (at == pos[v])) else np.nan for v in levels]
        ax.plot(list(pos.values()), med, "k-", lw=1, label="median")
        if bound is not None:
            ax.axhline(bound, color="C2", ls="--", lw=1, label="held below")
        if not numeric:
            ax.set_xticks(list(pos.values()), [str(v) for v in levels], rotation=15, ha="right", fontsize=7)
        ax.set_yscale("log")
        ax.set_xlabel(axis)
        ax.set_ylabel(metric)
    axs.flat[0].legend(fontsize=7)
    if heat:
        ax = axs.flat[len(swept)]
        a_levels = sorted({r.get(heat[0]) for r in rows})
        b_levels = sorted({r.get(heat[1]) for r in rows})
        grid = np.full((len(b_levels), len(a_levels)), np.nan)
        for i, b in enumerate(b_levels):
            for j, a in enumerate(a_levels):
                sel = [r for r in rows if r.get(heat[0]) == a and r.get(heat[1]) == b]
                v = [top if r["status"] != "ok" else r.get(metric) for r in sel]
                v = [x for x in v if x is not None and np.isfinite(x)]
                grid[i, j] = max(v) if v else np.nan
        im = ax.imshow(np.log10(grid), origin="lower", aspect="auto", cmap="viridis")
        ax.set_xticks(range(len(a_levels)), [_value(a) for a in a_levels], rotation=15, ha="right", fontsize=7)
        ax.set_yticks(range(len(b_levels)), [_value(b) for b in b_levels])
        ax.set_xlabel(heat[0])
        ax.set_ylabel(heat[1])
        ax.set_title(f"worst {metric} (log10), not held = top", fontsize=9)
        fig.colorbar(im, ax=ax)
    for ax in list(axs.flat)[panels:]:
        ax.axis("off")
    fig.suptitle(f"campaign {name}: {metric} per run")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return True


def write_docs(results, command):
    """The report of `results` into docs/campaigns.md (between the markers `campaign_NAME`, its
    headings one level down, headed by the `command` that measured it) and its plot into
    docs/campaign_NAME.png."""
    import shutil
    from docs_tables import splice
    _, campaign = read(results)
    name = campaign.get("name", Path(results).stem)
    text = report(results)
    shutil.copyfile(Path(results).parent / f"{name}.png", ROOT / "docs" / f"campaign_{name}.png")
    text = "\n".join(("##" + line if line.startswith("#") else line) for line in text.splitlines())
    text = text.replace(f"]({name}.png)", f"](campaign_{name}.png)")
    run = shlex.join([".venv/bin/python", "scripts/campaign.py", "run", _display(campaign.get("_file", "CAMPAIGN"))])
    head = f"Measured with `{command}`" if command.startswith(run) else f"Measured with `{run}`, reported with `{command}`"
    splice(ROOT / "docs" / "campaigns.md", f"campaign_{name}", f"{head}:\n\n{text}\n")
    print(f"wrote the report into docs/campaigns.md (campaign_{name}) and docs/campaign_{name}.png")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("results", type=Path)
    ap.add_argument("--out", type=Path)
    ap.add_argument("--write-docs", action="store_true", help="also into docs/campaigns.md and docs/campaign_NAME.png")
    args = ap.parse_args()
    if args.write_docs:
        write_docs(args.results, shlex.join([".venv/bin/python", "scripts/campaign_report.py", *sys.argv[1:]]))
    else:
        report(args.results, args.out)


if __name__ == "__main__":
    main()
