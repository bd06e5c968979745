"""docs/paper.md's tables: the reducers, the verdict rule and the page check."""

import csv
import re
import shutil
import subprocess

import pytest

from experiments import paper_claims as pc
from experiments import paper_table as pt

FIELDS = ["task", "variant", "kind", "seed", "frames", "eval_success_rate", "wall_time_s"]


def write_sweep(folder, rows, devices="1 x NVIDIA H100 80GB HBM3"):
    folder.mkdir(parents=True)
    with open(folder / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for task, variant, seed, frames, s in rows:
            w.writerow({"task": task, "variant": variant, "kind": "train", "seed": seed,
                        "frames": frames, "eval_success_rate": s, "wall_time_s": frames / 100})
    (folder / "report.md").write_text(f"# Sweep\n\nDevices: {devices}.\n")


CURVES = [("drawer-close", "FAC", 1, 10000, 0.5), ("drawer-close", "FAC", 1, 20000, 1.0),
          ("drawer-close", "FAC", 2, 10000, 1.0), ("drawer-close", "FAC", 2, 20000, 0.8),
          ("drawer-close", "FAC", 3, 20000, 0.0), ("drawer-close", "FAC", 3, 10000, 0.0)]


def test_cell_stats_of_a_tiny_summary(tmp_path):
    write_sweep(tmp_path / pt.RESULTS / "s", CURVES)
    src = pc.Source(("s",), "summary", "abc1234", "2027-01-01T00:00")
    data = pt.load_source(src, root=tmp_path)
    assert data["card"] == "1 x NVIDIA H100 80GB HBM3"
    (c,) = pt.cell_stats(data["runs"], budget=100_000).values()
    assert c["seeds"] == 3 and c["frames"] == 20000
    assert c["final"] == pytest.approx((1.0 + 0.8 + 0.0) / 3)  # sorted by frames
    assert c["auc"] == pytest.approx((0.75 + 0.9 + 0.0) / 3)
    assert (c["reached"], c["first"]) == (2, 15000)  # seeds 1 (20k) and 2 (10k)
    # a budget below seed 1's first 100% leaves only seed 2
    assert pt.cell_stats(data["runs"], budget=15_000)[("FAC", "drawer-close")]["reached"] == 1


def test_verdict_rule():
    assert pt.verdict(None, []) == "not run"
    assert pt.verdict("holds", []) == "agrees"
    assert pt.verdict("holds", ["1 seed"]) == "partly"
    assert pt.verdict("mixed", []) == "partly"
    assert pt.verdict("fails", ["state obs"]) == "disagrees"
    assert pt.outcome([True, True, False], "most") == "holds"
    assert pt.outcome([True, True, False], "all") == "mixed"
    assert pt.outcome([False], "all") == "fails"


def claim_on(tmp_path, rows, code_date="2027-01-01T00:00"):
    write_sweep(tmp_path / pt.RESULTS / "s", rows)
    src = pc.Source(("s",), "summary", "abc1234", code_date, obs="pixels", policy="weak",
                    value="VIP")
    ev = pc.Evidence(src, "solves", ("FAC",), ("drawer-close",))
    claim = pc.Claim("c", "FAC solves it", "Sec. 4.2", (ev,), tasks=("drawer-close",),
                     budget=20_000)
    rates = {"drawer-close": {"rate": 0.3, "search": {"0.0": 1.0}}}
    return pt.evaluate(claim, ev, rates, pc.CHANGES, root=tmp_path)


def test_one_seed_is_partly_three_are_agrees(tmp_path):
    solved = [("drawer-close", "FAC", s, 20000, 1.0) for s in (1, 2, 3)]
    assert claim_on(tmp_path / "a", solved)["verdict"] == "**agrees**"
    one = claim_on(tmp_path / "b", solved[:1])["verdict"]
    assert one.startswith("**partly**") and "1 seed" in one
    old = claim_on(tmp_path / "c", solved, code_date="2026-12-20T00:00")["verdict"]
    assert old.startswith("**partly**") and "code before 2aabde5, 6120778" in old


def test_missing_data_is_not_run_with_its_command():
    ev = pc.Evidence(None, command="fac sweep success-noise --seeds 3")
    claim = pc.Claim("c", "x", "Sec. 4.3", (ev,))
    assert pt.evaluate(claim, ev, {}, pc.CHANGES)["verdict"] == (
        "**not run** (`fac sweep success-noise --seeds 3`)")


def test_policy_rate_reads_the_calibration_record():
    rates = {"hammer": {"rate": 0.115, "search": {"0.0": 0.93, "0.5": 0.16}}}
    assert pt.policy_rate("weak", "hammer", rates) == 0.115
    assert pt.policy_rate("expert", "hammer", rates) == 0.93
    assert pt.policy_rate("expert+discretize+uniform(0.5)", "hammer", rates) == 0.16
    assert pt.policy_rate("expert+invert(0.5)", "hammer", rates) is None


def test_check_passes_on_the_committed_page():
    assert pt.main(["--check", str(pt.ROOT / "docs" / "paper.md")]) == 0


def test_check_fails_when_one_number_changes(tmp_path):
    page = (pt.ROOT / "docs" / "paper.md").read_text()
    head, block = page.split(pt.BEGIN)
    assert "final 0.97" in block
    changed = tmp_path / "paper.md"
    changed.write_text(head + pt.BEGIN + block.replace("final 0.97", "final 0.98", 1))
    assert pt.main(["--check", str(changed)]) == 1
    shutil.copy(pt.ROOT / "docs" / "paper.md", changed)
    assert pt.main(["--check", str(changed)]) == 0


def test_splice_needs_both_markers():
    with pytest.raises(ValueError):
        pt.splice("no markers here", "x")
    assert pt.splice(f"a\n{pt.BEGIN}\nold\n{pt.END}\nb", "new") == (
        f"a\n{pt.BEGIN}\nnew\n{pt.END}\nb")


def sources():
    return {id(e.source): e.source for s in pc.SECTIONS for c in s[1] for e in c.evidence
            if e.source is not None}.values()


@pytest.mark.skipif(shutil.which("git") is None, reason="needs git")
def test_sources_code_dates_are_their_commits():
    """Each source's code_date (compared with CHANGES) is its commit's time."""
    for src in [*sources()] + [pc.Source((), "", c, w) for c, w, _ in pc.CHANGES]:
        commit = re.findall(r"\b[0-9a-f]{7,40}\b", src.commit)[0]  # the first one named
        out = subprocess.run(["git", "log", "-1", "--format=%ad",
                              "--date=format:%Y-%m-%dT%H:%M", commit], cwd=pt.ROOT,
                             capture_output=True, text=True)
        if out.returncode:
            pytest.skip(f"commit {commit} not in this checkout")
        assert out.stdout.strip() == src.code_date, commit


def _nearest_notes(rel: str) -> str:
    """The NOTES.md / README.md text nearest a result path (its folder or the first above)."""
    folder = pt.results_path(rel)
    folder = folder if folder.is_dir() else folder.parent
    while folder != pt.results_path("").parent:
        notes = [folder / n for n in ("NOTES.md", "README.md") if (folder / n).exists()]
        if notes:
            return " ".join(n.read_text() for n in notes)
        folder = folder.parent
    return ""


def test_sources_commits_are_the_ones_their_notes_name():
    """Each commit a source names appears in the NOTES.md / README.md nearest its files (a
    source of two folders: in one of theirs)."""
    checked = 0
    for src in sources():
        text = " ".join(_nearest_notes(rel) for rel in src.paths)
        commits = re.findall(r"\b[0-9a-f]{7,40}\b", src.commit)
        assert commits, (src.paths, src.commit)
        if text:
            missing = [c for c in commits if c not in text]
            assert not missing, (src.paths, src.commit, missing)
            checked += 1
    assert checked >= 6


def test_probe_and_curve_files_become_runs():
    probe = [{"seed": 2, "frames": 10000, "success": 1.0, "wall_s": 5.0},
             {"seed": 2, "frames": 5000, "success": 0.0, "wall_s": 2.0}]
    (run,) = pt.to_runs(probe, "probe", task="hammer", variant="FAC")
    assert (run["task"], run["variant"], run["seed"]) == ("hammer", "FAC", 2)
    assert [p[:2] for p in run["curve"]] == [(5000, 0.0), (10000, 1.0)]
    curve = [{"variant": "clean", "frames": "10016", "eval_success_rate": "0.2",
              "wall_time_s": "131.2"},
             {"variant": "invert(0.5)", "frames": "10016.0", "eval_success_rate": "0.0",
              "wall_time_s": "131.2"}]
    runs = pt.to_runs(curve, "curve", task="door-open")
    assert [(r["variant"], r["seed"], r["curve"][0][0]) for r in runs] == [
        ("clean", 1, 10016), ("invert(0.5)", 1, 10016)]


def test_no_better_allows_the_second_variant_at_most_0_1_above_the_first():
    from experiments.paper_compare import TESTS

    stats = {("prior", "a"): {"auc": 0.3}, ("BC", "a"): {"auc": 0.35},
             ("prior", "b"): {"auc": 0.3}, ("BC", "b"): {"auc": 0.45}}
    ev = pc.Evidence(None, "no_better", ("prior", "BC"), ("a", "b"))
    assert TESTS["no_better"](stats, ev, {}) == ([True, False], "a 0.35 vs 0.30; b 0.45 vs 0.30")


def test_fails_holds_only_where_no_seed_reaches_100():
    from experiments.paper_compare import TESTS

    stats = {("DrQ-v2*", "a"): {"reached": 0, "seeds": 3, "final": 0.2},
             ("DrQ-v2*", "b"): {"reached": 1, "seeds": 3, "final": 0.4}}
    ev = pc.Evidence(None, "fails", ("DrQ-v2*",), ("a", "b"))
    flags, text = TESTS["fails"](stats, ev, {})
    assert flags == [True, False]
    assert text == ("a DrQ-v2* 100% on 0/3 seeds, final 0.20; "
                    "b DrQ-v2* 100% on 1/3 seeds, final 0.40")
