"""The paper's simulated claims beside our committed results, as markdown tables.

Every number comes from a committed file under RESULTS through the reducers below and the
comparisons of `experiments/paper_compare.py`; the claims, their sources and the paper's
numbers are data (`experiments/paper_claims.py`).

    python -m experiments.paper_table                    # print the tables
    python -m experiments.paper_table --write docs/paper.md   # replace the page's tables
    python -m experiments.paper_table --check docs/paper.md   # exit 1 if the page differs

Verdict rule (`verdict`): no data -> "not run" (with the command that runs it); the
comparison holds on every task -> "agrees" only when nothing falls short of the paper's setting
(>= 3 seeds, its frame budget, its observations, its network size, all its tasks, policy priors
no stronger than its 0-45% and no oracle value prior, code unchanged since in what alters
learning), else "partly"; holds on some tasks -> "partly"; on none -> "disagrees". The
shortfalls are printed beside each verdict.
"""

from __future__ import annotations

import argparse
import csv
import json
import re
import statistics
import sys
from pathlib import Path

from experiments.paper_compare import TESTS, kfr, policy_rate, span

ROOT = Path(__file__).resolve().parents[1]
RESULTS = "results"  # every source path is relative to this folder
BEGIN, END = "<!-- paper_table:begin -->", "<!-- paper_table:end -->"
PAPER = {"obs": "pixels", "hidden": 1024, "seeds": 3, "prior_max": 0.45}


# ---- reading (the only I/O besides main) -------------------------------------------------

def results_path(rel: str, root: Path = ROOT) -> Path:
    return root / RESULTS / rel


def read_rows(path: Path) -> list[dict]:
    """A CSV's rows or a JSONL file's objects."""
    if path.suffix == ".jsonl":
        return [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def card_of(folder: Path) -> str | None:
    """The devices a sweep's report.md names ("Devices: 1 x NVIDIA H100 80GB HBM3."), else
    the card of the folder's NOTES.md ("Card: **NVIDIA H200**")."""
    for name, pattern in (("report.md", r"^Devices: (.+?)\.?$"),
                          ("NOTES.md", r"^Card: \**([^*(]+?)\**\s*(?:\(|$)")):
        f = folder / name
        m = re.search(pattern, f.read_text(), re.M) if f.exists() else None
        if m:
            return m.group(1)
    return None


def load_source(src, root: Path = ROOT) -> dict:
    """A source's runs (`to_runs`) and the card its folder names."""
    runs, card = [], None
    tasks = src.task if isinstance(src.task, tuple) else (src.task,) * len(src.paths)
    for rel, task in zip(src.paths, tasks):
        path = results_path(rel, root)
        rows = read_rows(path / "summary.csv" if path.is_dir() else path)
        runs += to_runs(rows, src.format, task=task, variant=src.variant)
        card = card or card_of(path if path.is_dir() else path.parent)
    return {"runs": runs, "card": src.card or card or "?"}


# ---- pure reducers -----------------------------------------------------------------------

def to_runs(rows: list[dict], fmt: str, task: str | None = None,
            variant: str | None = None) -> list[dict]:
    """Rows of a sweep summary.csv (`summary`), an eval_probe JSONL (`probe`) or a one-run
    metrics CSV (`curve`, optionally with a variant column) as runs: task, variant, seed and
    the (frames, evaluation success, wall s) curve sorted by frames."""
    keys = {"summary": ("eval_success_rate", "wall_time_s"), "probe": ("success", "wall_s"),
            "curve": ("eval_success_rate", "wall_time_s")}[fmt]
    runs: dict = {}
    for r in rows:
        k = (r.get("task", task), r.get("variant", variant), int(float(r.get("seed", 1))))
        runs.setdefault(k, []).append((int(float(r["frames"])), float(r[keys[0]]),
                                       float(r.get(keys[1]) or "nan")))
    return [{"task": t, "variant": v, "seed": s, "curve": sorted(c)}
            for (t, v, s), c in sorted(runs.items())]


def first_at(curve, level: float = 1.0) -> int | None:
    """Frames of the curve's first evaluation at >= level, if any."""
    return next((f for f, s, _ in curve if s >= level), None)


def cell_stats(runs: list[dict], budget: int) -> dict:
    """Per (variant, task): seeds, frames run, final and over-the-run mean success (means
    over seeds), seeds reaching 100% within `budget`, their median frames, last wall s."""
    cells: dict = {}
    for r in runs:
        cells.setdefault((r["variant"], r["task"]), []).append(r["curve"])
    out = {}
    for key, curves in cells.items():
        # evaluations land on whole iterations: 100,480 frames is a 100k run's last
        firsts = [first_at([p for p in c if p[0] <= budget * 1.01]) for c in curves]
        hit = [f for f in firsts if f is not None]
        out[key] = {"seeds": len(curves), "frames": max(c[-1][0] for c in curves),
                    "final": statistics.mean(c[-1][1] for c in curves),
                    "auc": statistics.mean(statistics.mean(s for _, s, _ in c) for c in curves),
                    "reached": len(hit), "first": statistics.median(hit) if hit else None,
                    "wall": statistics.mean(c[-1][2] for c in curves)}
    return out


def outcome(flags: list[bool], need: str = "all") -> str:
    """holds / mixed / fails from per-task results: `all` needs every task, `most` more than
    half."""
    n = sum(flags)
    if need == "most":
        return "holds" if n * 2 > len(flags) else ("mixed" if n else "fails")
    return "holds" if n == len(flags) else ("mixed" if n else "fails")


def verdict(result: str | None, shortfalls: list[str]) -> str:
    """The verdict rule of the module docstring."""
    if result is None:
        return "not run"
    if result == "holds":
        return "partly" if shortfalls else "agrees"
    return "partly" if result == "mixed" else "disagrees"


def shortfalls(claim, ev, src, stats: dict, rates: dict, changes) -> list[str]:
    """What keeps this evidence from the paper's setting (empty: the paper's setting)."""
    cells = [c for (v, t), c in stats.items() if v in ev.variants and t in ev.tasks]
    out = []
    seeds = min((c["seeds"] for c in cells), default=0)
    if seeds < PAPER["seeds"]:
        out.append(f"{seeds} seed" + ("s" if seeds != 1 else ""))
    frames = max((c["frames"] for c in cells), default=0)
    if frames < claim.budget * 0.99:
        out.append(f"{kfr(frames)} of {kfr(claim.budget)} frames")
    if src.obs != PAPER["obs"]:
        out.append(f"{src.obs} obs")
    if src.hidden != PAPER["hidden"]:
        out.append(f"hidden {src.hidden}")
    if len(ev.tasks) < len(claim.tasks):
        out.append(f"{len(ev.tasks)} of {len(claim.tasks)} tasks")
    if claim.priors_matter:
        top = max((policy_rate(src.policy, t, rates) or 0.0 for t in ev.tasks), default=0.0)
        if top > PAPER["prior_max"]:
            out.append(f"policy prior up to {top:.2f} alone")
        if src.value == "oracle":
            out.append("oracle value prior")
    later = [c for c, when, _ in changes if src.code_date < when]
    return out + ([f"code before {', '.join(later)}"] if later else [])


# ---- priors' measured rates (priors/weights/weak.json) --------------------------------------

RATES = "priors/weights/weak.json"  # relative to the repository root: a product file, not a result


def prior_text(src, tasks, rates: dict) -> str:
    """The source's priors with the policy prior's measured rate on these tasks."""
    if src.policy == "none":
        return "no priors"
    r = [policy_rate(src.policy, t, rates) for t in tasks]
    n = "200" if src.policy == "weak" else "100"
    alone = f" (alone {span(r)}, {n} resets)" if any(x is not None for x in r) else ""
    return f"`{src.policy}`{alone} + {src.value} value + {src.success} success"


# ---- rows, tables, the page ---------------------------------------------------------------

def evaluate(claim, ev, rates: dict, changes, root: Path = ROOT) -> dict:
    """One evidence row: our setting, our number and the verdict with its shortfalls."""
    if ev.source is None:
        return {"ours": ev.setting or "-", "number": ev.note or "-",
                "verdict": f"**not run** (`{ev.command}`)"}
    src = ev.source
    data = load_source(src, root)
    stats = cell_stats(data["runs"], claim.budget)
    missing = [(v, t) for v in ev.variants for t in ev.tasks if (v, t) not in stats]
    if missing:
        raise ValueError(f"{claim.id}: {src.paths} has no runs of {missing}")
    result, text = TESTS[ev.test](stats, ev, rates)
    if isinstance(result, list):
        result = outcome(result, ev.need)
    short = shortfalls(claim, ev, src, stats, rates, changes)
    cells = [stats[v, t] for v in ev.variants for t in ev.tasks]
    seeds = sorted({c["seeds"] for c in cells})
    ours = (f"{src.obs}, {prior_text(src, ev.tasks, rates) if claim.priors_matter else ''}"
            f"{', ' if claim.priors_matter else ''}{'/'.join(map(str, seeds))} "
            f"seed{'s' if seeds != [1] else ''}, "
            f"{kfr(max(c['frames'] for c in cells))} frames, hidden {src.hidden}; "
            f"{data['card']}, {src.commit} ({', '.join(f'`{p}`' for p in src.paths)})")
    v = verdict(result, short)
    tail = f" (short of the paper's: {', '.join(short)})" if short else ""
    return {"ours": ours, "number": text + (f" ({ev.note})" if ev.note else ""),
            "verdict": f"**{v}**{tail}"}


def claim_rows(claims, rates: dict, changes, root: Path = ROOT) -> list[str]:
    out = ["| id | claim (paper) | paper's setting | ours | our number | verdict |",
           "|---|---|---|---|---|---|"]
    for c in claims:
        for i, ev in enumerate(c.evidence):
            r = evaluate(c, ev, rates, changes, root)
            head = (f"{c.id} | {c.statement} | {c.paper_setting}" if i == 0
                    else f"{c.id} | (same claim) | ")
            out.append(f"| {head} | {r['ours']} | {r['number']} | {r['verdict']} |")
    return out


def prior_rows(paper_prior: dict, rates: dict) -> list[str]:
    """Per task: the paper's prior alone (App. A.5, Tab. 6) beside ours, measured."""
    out = ["| task | paper's prior (Tab. 6) | `weak` (200 resets, Wilson 95%) | "
           "`expert+discretize+uniform(0.5)` (100 resets) | `expert` (100 resets) |",
           "|---|---|---|---|---|"]
    for t, p in paper_prior.items():
        w = rates[t]
        out.append(f"| {t} | {p:.2f} | {w['rate']:.3f} [{w['rate_ci95'][0]:.3f}, "
                   f"{w['rate_ci95'][1]:.3f}] | "
                   f"{policy_rate('expert+discretize+uniform(0.5)', t, rates):.2f} | "
                   f"{policy_rate('expert', t, rates):.2f} |")
    return out


def render(root: Path = ROOT) -> str:
    """The page's generated block (between the markers), from the committed files."""
    from experiments import paper_claims as pc

    weak = json.loads((root / RATES).read_text())
    rates = weak["tasks"]
    meta = {t: rates[t] for t in pc.PAPER_PRIOR}
    dates = sorted({(v["date"], v["commit"]) for v in meta.values()})
    lines = ["<!-- generated by `python -m experiments.paper_table --write docs/paper.md` "
             "from the files named; edit experiments/paper_claims.py, not this block -->", ""]
    for title, claims in pc.SECTIONS:
        lines += [f"### {title}", "", *claim_rows(claims, rates, pc.CHANGES, root), ""]
    lines += ["Code changes that alter learning, named in the verdicts: " + "; ".join(
        f"{c} ({when[:10]}): {what}" for c, when, what in pc.CHANGES)
        + " (docs/results.md, \"What changed since a result was measured\").", ""]
    lines += ["### The policy priors alone", "",
              f"Success of each policy prior acting alone at action repeat 2 (`{RATES}`: "
              f"{weak['family']}, C engine, " + ", ".join(f"{c} on {d}" for d, c in dates)
              + "; the expert and the 0.5 level from its 100-reset search):", "",
              *prior_rows(pc.PAPER_PRIOR, rates), ""]
    return "\n".join(lines)


def splice(page: str, block: str) -> str:
    """The page with the text between the markers replaced by `block`."""
    if page.count(BEGIN) != 1 or page.count(END) != 1 or page.index(BEGIN) > page.index(END):
        raise ValueError(f"the page needs one {BEGIN} before one {END}")
    head, rest = page.split(BEGIN)
    return f"{head}{BEGIN}\n{block}\n{END}{rest.split(END, 1)[1]}"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--write", metavar="PAGE", help="replace PAGE's table between the markers")
    g.add_argument("--check", metavar="PAGE", help="exit 1 when PAGE's table differs")
    a = p.parse_args(argv)
    block = render()
    if not (a.write or a.check):
        print(block)
        return 0
    page_path = Path(a.write or a.check)
    page = page_path.read_text()
    new = splice(page, block)
    if a.check:
        if new != page:
            print(f"{page_path}: its table differs from `python -m experiments.paper_table`; "
                  f"run it with --write {page_path}", file=sys.stderr)
            return 1
        return 0
    page_path.write_text(new)
    return 0


if __name__ == "__main__":
    sys.exit(main())
