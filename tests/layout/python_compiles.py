#!/usr/bin/env python3
"""Every committed Python file compiles with the Python that runs the tests.

The scripts the tests do not run (tests/bench/launch_bench.py) would otherwise carry a syntax
error unnoticed: one did (a backslash in an f-string expression, refused before Python 3.12).
Extra paths after SOURCE_DIR are checked too (the test that proves the check can fail).

Usage: python_compiles.py SOURCE_DIR [EXTRA.py ...]
"""
import sys
from pathlib import Path

from committed_files import committed_files


def main():
    source = Path(sys.argv[1])
    files = [source / name for name in committed_files(source, "*.py")]
    files += [Path(extra) for extra in sys.argv[2:]]
    if not files:
        print(f"no Python files under {source}: expected at least tests/bench/launch_bench.py")
        return 1
    bad = 0
    for path in files:
        try:
            compile(path.read_bytes(), str(path), "exec")
        except SyntaxError as error:
            print(f"{path}:{error.lineno}: {error.msg}")
            bad += 1
        except OSError as error:
            print(f"{path}: cannot read: {error.strerror}")
            bad += 1
    print(f"{len(files) - bad} of {len(files)} Python files compile")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
