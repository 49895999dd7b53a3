"""Compares one recorded series of two run.db files (sqlite3, independent of
amflow's code), row for row and column for column, and prints one JSON object:
  rows: [rows in A, rows in B], columns: the columns compared,
  same_times: whether both have the same times in the same order,
  max_abs: {column: max |A - B|} over rows of equal index,
  first_diff: {row, t, column, a, b} of the first unequal value, or null.
Usage: compare_series.py A.db B.db TABLE"""
import json
import math
import sqlite3
import sys


def rows(path, table):
    db = sqlite3.connect(path)
    cur = db.execute('SELECT * FROM "%s" ORDER BY rowid' % table)
    cols = [d[0] for d in cur.description]
    return cols, cur.fetchall()


def main():
    a_path, b_path, table = sys.argv[1:4]
    ca, ra = rows(a_path, table)
    cb, rb = rows(b_path, table)
    out = {"rows": [len(ra), len(rb)], "columns": ca, "same_columns": ca == cb,
           "max_abs": {}, "first_diff": None}
    ti = ca.index("t")
    out["same_times"] = [r[ti] for r in ra] == [r[ti] for r in rb]
    for i, (x, y) in enumerate(zip(ra, rb)):
        for j, c in enumerate(ca):
            u, v = x[j], y[j]
            if u == v:
                d = 0.0
            elif isinstance(u, (int, float)) and isinstance(v, (int, float)):
                d = abs(u - v) if math.isfinite(u) and math.isfinite(v) else math.inf
            else:
                d = math.inf
            out["max_abs"][c] = max(out["max_abs"].get(c, 0.0), d)
            if d != 0.0 and out["first_diff"] is None:
                out["first_diff"] = {"row": i, "t": x[ti], "column": c, "a": u, "b": v}
    print(json.dumps(out))


if __name__ == "__main__":
    main()
