"""The comparisons behind docs/paper.md's verdicts: pure functions of `paper_table.cell_stats`
(per variant and task: seeds, frames, final, mean success over the run, seeds reaching 100%,
their median frames, wall s), each giving per-task flags (or an outcome) and the row's text.
"""

from __future__ import annotations

import re


def kfr(frames) -> str:
    return "-" if frames is None else f"{frames / 1000:.0f}k"


def policy_rate(spec: str, task: str, rates: dict) -> float | None:
    """A policy prior's success alone on `task` at action repeat 2: `weak`'s 200-reset rate,
    the expert's and `expert+discretize+uniform(p)`'s 100-reset rates of weak.json's search."""
    t = rates.get(task)
    if t is None or spec in ("none", ""):
        return None
    if spec == "weak":
        return t["rate"]
    m = re.fullmatch(r"expert(?:\+discretize\+uniform\(([\d.]+)\))?", spec)
    return t["search"].get(str(float(m.group(1) or 0.0))) if m else None


def span(values) -> str:
    v = [x for x in values if x is not None]
    return "?" if not v else (f"{min(v):.2f}" if min(v) == max(v) else
                              f"{min(v):.2f}-{max(v):.2f}")


# ---- the comparisons: (per-task flags, text) from cell_stats ------------------------------

def _c(stats, v, t):
    return stats.get((v, t))


def t_solves(stats, ev, rates):
    """Every seed reaches 100% within the budget."""
    (v,) = ev.variants
    cells = [(t, _c(stats, v, t)) for t in ev.tasks]
    return ([c["reached"] == c["seeds"] for _, c in cells],
            "; ".join(f"{t} {kfr(c['first'])} ({c['reached']}/{c['seeds']}, final "
                      f"{c['final']:.2f})" for t, c in cells))


def t_fails(stats, ev, rates):
    """No seed reaches 100% within the budget."""
    (v,) = ev.variants
    cells = [(t, _c(stats, v, t)) for t in ev.tasks]
    return ([c["reached"] == 0 for _, c in cells],
            "; ".join(f"{t} {v} 100% on {c['reached']}/{c['seeds']} seeds, final "
                      f"{c['final']:.2f}" for t, c in cells))


def t_below(stats, ev, rates):
    """Each variant's mean success over the run below the reference's."""
    ref, *others = ev.variants
    flags, parts = [], []
    for t in ev.tasks:
        a = _c(stats, ref, t)["auc"]
        flags += [_c(stats, v, t)["auc"] < a for v in others]
        parts.append(f"{t} {a:.2f} vs " + "/".join(f"{_c(stats, v, t)['auc']:.2f}"
                                                 for v in others))
    return flags, "; ".join(parts)


def _per_task(ev, judge):
    """(flags, text) of `judge(task) -> (flag, text)` over the claim's tasks."""
    judged = [judge(t) for t in ev.tasks]
    return [f for f, _ in judged], "; ".join(x for _, x in judged)


def _first_against_rest(stats, ev, holds):
    """Per task, whether `holds(first variant's mean success, the others')` and the line."""
    v0 = ev.variants[0]

    def judge(t):
        a = {v: _c(stats, v, t)["auc"] for v in ev.variants}
        rest = [x for v, x in a.items() if v != v0]
        return holds(a[v0], rest), f"{t} {a[v0]:.2f} (others {span(rest)})"
    return _per_task(ev, judge)


def t_lowest(stats, ev, rates):
    """The first variant's mean success over the run the lowest of all."""
    return _first_against_rest(stats, ev, lambda x, rest: x < min(rest))


def t_highest(stats, ev, rates):
    """The first variant's mean success over the run at least every other's."""
    return _first_against_rest(stats, ev, lambda x, rest: x >= max(rest))


def _pair(stats, ev, holds):
    """Per task, `holds(first variant's mean success over the run, the second's)`; the line
    gives the second's before the first's."""
    a, b = ev.variants
    cells = [(t, _c(stats, a, t)["auc"], _c(stats, b, t)["auc"]) for t in ev.tasks]
    return ([holds(x, y) for _, x, y in cells],
            "; ".join(f"{t} {y:.2f} vs {x:.2f}" for t, x, y in cells))


def t_similar(stats, ev, rates):
    """The two variants' mean success over the run within 0.1."""
    return _pair(stats, ev, lambda x, y: abs(x - y) <= 0.1)


def t_no_better(stats, ev, rates):
    """The second variant's mean success over the run at most 0.1 above the first's."""
    return _pair(stats, ev, lambda x, y: y <= x + 0.1)


def t_noisy_solves(stats, ev, rates):
    """The noisy prior below the clean one over the run, and every seed still reaching 100%."""
    clean, noisy = ev.variants

    def judge(t):
        c, n = _c(stats, clean, t), _c(stats, noisy, t)
        return (n["auc"] < c["auc"] and n["reached"] == n["seeds"],
                f"{t} {n['auc']:.2f} vs {c['auc']:.2f}, 100% {n['reached']}/{n['seeds']}"
                f" at {kfr(n['first'])}")
    return _per_task(ev, judge)


def t_invert(stats, ev, rates):
    """invert(0.2) reaches 100% on every seed, invert(0.5) not."""
    mild, strong = ev.variants

    def judge(t):
        m, s = _c(stats, mild, t), _c(stats, strong, t)
        return (m["reached"] == m["seeds"] and s["reached"] < s["seeds"],
                f"{t} invert(0.2) {kfr(m['first'])} ({m['reached']}/{m['seeds']}), "
                f"invert(0.5) {kfr(s['first'])} ({s['reached']}/{s['seeds']}, "
                f"final {s['final']:.2f})")
    return _per_task(ev, judge)


def t_slower(stats, ev, rates):
    """The baseline's first 100% later than FAC's (never counts as later)."""
    fac, base = ev.variants

    def judge(t):
        f, b = _c(stats, fac, t)["first"], _c(stats, base, t)["first"]
        return (f is not None and (b is None or b > f),
                f"{t} {base} {kfr(b) if b else 'never'} vs {fac} {kfr(f)}")
    return _per_task(ev, judge)


def t_few_solved(stats, ev, rates):
    """A fraction solved <= 2/8 holds, >= 3/4 fails, between is mixed (outcome, not flags)."""
    (v,) = ev.variants
    solved = [t for t in ev.tasks if _c(stats, v, t)["reached"] == _c(stats, v, t)["seeds"]]
    frac = len(solved) / len(ev.tasks)
    res = "holds" if frac <= 0.25 else ("fails" if frac >= 0.75 else "mixed")
    return res, (f"{len(solved)} of {len(ev.tasks)} tasks run reach 100%"
                 + (f" ({', '.join(solved)})" if solved else ""))


def t_far_below(stats, ev, rates):
    """FAC's final success at least 0.5 above its policy prior's own rate (the paper's
    smallest gap is 0.55)."""
    (v,) = ev.variants

    def judge(t):
        f, p = _c(stats, v, t)["final"], policy_rate(ev.prior_alone, t, rates)
        return f - p >= 0.5, f"{t} {f:.2f} vs {p:.2f}"
    flags, text = _per_task(ev, judge)
    return flags, "FAC final vs the prior alone: " + text


def t_wall_ratio(stats, ev, rates):
    """FAC's wall time over DrQ-v2's within a factor 1.5 of the paper's 2.22 (71m17s/32m2s)."""
    fac, base = ev.variants

    def judge(t):
        w, b = _c(stats, fac, t)["wall"], _c(stats, base, t)["wall"]
        return 2.22 / 1.5 <= w / b <= 2.22 * 1.5, f"{t} {w:.0f} s / {b:.0f} s = {w / b:.2f}x"
    return _per_task(ev, judge)


def t_wall_under(stats, ev, rates):
    """A run of the budget within the paper's 1h11m17s."""
    (v,) = ev.variants
    cells = [(t, _c(stats, v, t)["wall"]) for t in ev.tasks]
    return [w <= 4277 for _, w in cells], "; ".join(f"{t} {w:.0f} s" for t, w in cells)


TESTS = {f.__name__[2:]: f for f in (t_solves, t_fails, t_below, t_lowest, t_highest, t_similar,
                                     t_no_better, t_noisy_solves, t_invert, t_slower,
                                     t_few_solved, t_far_below, t_wall_ratio, t_wall_under)}
