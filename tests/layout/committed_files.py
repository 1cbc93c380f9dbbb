"""The repository's committed files matching a pattern, for the layout checks."""
import subprocess
from pathlib import Path


def committed_files(source, pattern):
    """`git ls-files PATTERN` under SOURCE as paths relative to it; outside a git checkout (a
    source tarball), every matching file but the build trees'."""
    source = Path(source)
    listed = subprocess.run(["git", "-C", str(source), "ls-files", pattern], capture_output=True,
                            text=True)
    if listed.returncode == 0:
        return [Path(name) for name in listed.stdout.split()]
    return [p.relative_to(source) for p in sorted(source.rglob(pattern))
            if not any(part.startswith("build") for part in p.relative_to(source).parts)]
