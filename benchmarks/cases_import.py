"""Import-time case (project only, no baseline): wall time of ``python -c "import glider_casadi"``
minus that of ``python -c "pass"`` in fresh child processes (medians of interleaved runs; the
first, untimed run of each warms the file cache)."""

from __future__ import annotations

import subprocess
import sys
import time

from benchmarks.harness import REPO_ROOT, Candidate, Settings, case, measure, project_only


def _python(code: str) -> Candidate:
    """Candidate running ``python -c code`` in a fresh process (cwd the repository root)."""
    return Candidate(code, lambda: subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, check=True))


@case
def import_time(settings: Settings) -> list[dict]:
    """Import time of glider_casadi [s, wall]."""
    package, bare = measure(settings, [_python("import glider_casadi"), _python("pass")], clock=time.perf_counter)
    return [
        project_only(
            "import glider_casadi",
            settings,
            package.median - bare.median,
            "wall",
            "wall time of a fresh `import glider_casadi` minus a bare interpreter start",
        )
    ]
