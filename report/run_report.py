#!/usr/bin/env python3
"""convoy report's entry script (what `convoy report` runs with /usr/bin/python3): the paper's
figures and report.md from run records. The work is in the package convoy_report next to this
file; see convoy_report/cli.py for the command line and the outputs.

    run_report.py DIR [DIR2 ...] --out OUT [--csv] [--python-dir BUILD/python]
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from convoy_report.cli import main  # noqa: E402 (after the path is set)

if __name__ == "__main__":
    sys.exit(main())
