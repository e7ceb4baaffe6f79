"""Tables 1-4 of the paper (and the full static-audit and corruption sweeps) as CSV.

Values are written at full precision (``repr`` of the float), so the CSVs are data; the
rounded, side-by-side view is ``report.md``. A table whose rows were not computed (``--quick``
skips the Jacksboro stride-1 and stride-2 experiments) has only the rows that were.
"""

from __future__ import annotations

import csv
from pathlib import Path
from typing import Any

DATASET_LABEL = {"jacksboro": "Jacksboro", "topobathy": "Topobathy"}
TABLE4_CASES = (("baseline", "Baseline"), ("missing_10", "10 missing facets"),
                ("duplicate_10", "10 duplicated facets"), ("orphan_10", "10 orphan vertices"),
                ("flips", "8500 diagonal flips"), ("sliver", "Coordinate sliver"))


def _write(path: Path, header: list[str], rows: list[list[Any]]) -> Path:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(header)
        w.writerows(rows)
    return path


def table1(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["dataset", "V", "E", "F", "boundary_edges", "min_angle_deg", "q_min",
            "max_R_chi_float", "max_R_chi_exact", "meshes_in_max"]
    rows = []
    for name, t in r["4.1"]["table1"].items():
        rows.append([DATASET_LABEL[name], t["V"], t["E"], t["F"], t["boundary_edges"],
                     t["min_angle"], t["q_min"], t["max_residual_float"],
                     t["max_residual_exact"], r["4.1"]["by_dataset"][name]["meshes"]])
    return head, rows


def table2(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["dataset", "stride", "comparison", "changed_percent", "local_rmse",
            "max_abs_change", "mean_U", "max_U"]
    rows = []
    for name, loc in r.get("4.2", {}).items():
        env = r["4.3"][name]
        for cmp_ in ("main-adaptive", "checkerboard-adaptive"):
            c = loc[cmp_]
            rows.append([DATASET_LABEL[name], loc["stride"],
                         cmp_.replace("checkerboard", "checker"), c["changed_percent"],
                         c["rmse"], c["max_abs"], env["mean"], env["max"]])
    return head, rows


def table3(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["dataset", "stride", "vertices", "rmse_1e4", "mae_1e4"]
    rows = [[DATASET_LABEL[name], row["stride"], row["vertices"], row["rmse_1e4"],
             row["mae_1e4"]]
            for name, tab in r.get("4.4", {}).items() for row in tab.values()]
    return head, rows


def table4(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["case", "chi", "sum_k", "R_chi_float", "R_chi_exact", "min_angle_deg", "q_min"]
    t = r["4.6"]["table4"]
    rows = [[label, t[k]["chi"], t[k]["sum_k"], t[k]["residual_float"],
             t[k]["residual_exact"], t[k]["min_angle"], t[k]["q_min"]]
            for k, label in TABLE4_CASES]
    return head, rows


def static_audit(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["dataset", "stride", "rule", "V", "E", "F", "boundary_edges", "chi", "sum_k",
            "R_chi_exact", "sum_k_float", "R_chi_float", "min_angle_deg", "q_min"]
    rows = [[m["dataset"], m["stride"], m["rule"], m["V"], m["E"], m["F"],
             m["boundary_edges"], m["chi"], m["sum_k"], m["residual_exact"], m["sum_k_float"],
             m["residual_float"], m["min_angle"], m["q_min"]] for m in r["4.1"]["meshes"]]
    return head, rows


def corruption(r: dict[str, Any]) -> tuple[list[str], list[list[Any]]]:
    head = ["family", "k", "V", "E", "F", "chi", "sum_k", "R_chi_exact", "sum_k_float",
            "R_chi_float"]
    c = r["4.5"]
    rows = [[fam, k, e["V"], e["E"], e["F"], e["chi"], e["sum_k"], e["residual_exact"],
             e["sum_k_float"], e["residual_float"]]
            for fam in ("missing", "duplicate", "orphan") for k, e in c[fam].items()]
    return head, rows


TABLES = {"table1.csv": table1, "table2.csv": table2, "table3.csv": table3,
          "table4.csv": table4, "static_audit.csv": static_audit,
          "corruption.csv": corruption}


def write_tables(results: dict[str, Any], outdir: Path) -> list[Path]:
    return [_write(outdir / name, *fn(results)) for name, fn in TABLES.items()]
