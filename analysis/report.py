#!/usr/bin/python3
"""The report: the paper's figures and tables regenerated from fedrl run and sweep directories.

    report.py DIR... --out REPORT_DIR     writes REPORT_DIR/report.md and its PNG figures
    report.py --check-g                   checks g(lambda, n) against the closed forms

A DIR holding aggregate.csv is a sweep (fedrl sweep --out DIR); one holding summary.json is a
single run (fedrl run --out DIR). What a sweep holds is read from its swept-key columns, not from
its name. Every number in the report comes from the inputs, except those in the columns and
sentences marked "paper", which are the paper's reported values.

Uses only the system python's matplotlib (Agg) and numpy plus the standard library. This file is
the entry point; the report itself is the package fedrl_report beside it (and gfunc.py).
"""
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401
    import numpy  # noqa: F401
except ImportError as e:  # pragma: no cover
    sys.stderr.write(
        f"report.py: {e}. The report needs matplotlib and numpy for /usr/bin/python3 "
        "(Debian: apt-get install python3-matplotlib python3-numpy).\n")
    sys.exit(3)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fedrl_report.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
