import csv

import pytest

from experiments.collapses import collapsed, table


@pytest.mark.parametrize("curve, want", [
    ([0.0, 0.9, 1.0, 0.4], True),     # reached 0.9, then below 0.5
    ([0.0, 0.4, 0.9, 1.0], False),    # low only before success
    ([0.0, 0.8, 0.3, 0.8], False),    # never reached 0.9
    ([1.0, 0.5, 0.6], False),         # 0.5 is not below 0.5
    ([], False),
])
def test_collapsed_needs_success_then_a_fall(curve, want):
    assert collapsed(curve, 0.9, 0.5) is want


def test_table_counts_collapses_per_task_and_variant(tmp_path):
    rows = []
    for seed, curve in ((1, (0.2, 1.0, 0.1)), (2, (0.2, 1.0, 1.0))):
        for i, s in enumerate(curve):
            rows.append({"task": "drawer-close", "variant": "FAC", "seed": seed,
                         "frames": 5000 * (i + 1), "eval_success_rate": s, "q_max": 10.0 * i})
    with open(tmp_path / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    (got,) = table(str(tmp_path))
    assert (got["runs"], got["collapses"], got["final"], got["best"]) == (2, 1, 0.55, 1.0)
