"""Running one test of a Python test script under tests/ (ctest calls each script with a test's
name): in a scratch directory of its own, a line saying how it ended, and its exit status.

Every tempfile.mkdtemp() of the test lands in the scratch directory (tempfile.tempdir): launches'
out directories, copied scenarios, keystores. It is removed when the test passes and kept when
it fails (its path printed), for whoever reads the failure.
"""
import shutil
import tempfile
from pathlib import Path


def run_test(name, test, failures, on_failure=None):
    """Runs test(); `failures`: the exception types that mean "failed" (anything else propagates,
    and the scratch directory stays). on_failure(): called first after a failure (a report).
    Returns the exit status: 0 passed, 1 failed."""
    scratch = Path(tempfile.mkdtemp(prefix=f"convoy-test-{name[:32]}-"))
    tempfile.tempdir = str(scratch)
    try:
        test()
    except failures as failure:
        if on_failure is not None:
            on_failure()
        print(f"FAILED {name}: {failure}")
        print(f"  the test's files are kept in {scratch}")
        return 1
    finally:
        tempfile.tempdir = None
    shutil.rmtree(scratch, ignore_errors=True)
    print(f"PASSED {name}")
    return 0
