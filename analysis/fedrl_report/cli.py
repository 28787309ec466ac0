"""The command line of analysis/report.py: DIR... --out REPORT_DIR builds the report,
--check-g checks g(lambda, n) against its closed forms. Exit codes: 0 done (or g ok), 1 a g
check failed, 2 a usage error or a bad input (one message naming the file, line and column or
key; nothing written)."""
import sys
import argparse

import gfunc

from .build import build
from .inputs import BadInput

DESCRIPTION = ("The report: the paper's figures and tables regenerated from fedrl run and sweep "
               "directories.")


def main(argv):
    ap = argparse.ArgumentParser(description=DESCRIPTION)
    ap.add_argument("dirs", nargs="*", help="run or sweep directories")
    ap.add_argument("--out", default="report", help="report directory (default: report)")
    ap.add_argument("--check-g", action="store_true", help="check g against its closed forms")
    a = ap.parse_args(argv)
    if a.check_g:
        bad = gfunc.check()
        for b in bad:
            print("FAIL", b)
        print("g(lambda, n): %s" % ("ok" if not bad else f"{len(bad)} failure(s)"))
        return 1 if bad else 0
    if not a.dirs:
        ap.error("give at least one run or sweep directory")
    try:
        path, nfig = build(a.dirs, a.out)
    except BadInput as e:
        sys.stderr.write(f"fedrl: {e}\n")
        return 2
    print(f"report: {path} ({nfig} figures)")
    return 0
