"""Report steps in a fresh interpreter of their own, so that their memory never joins the episode's.

Drawing the final picture (a software GL context and its renderer, ~150-200 MB) and the plots
(matplotlib, ~80 MB) after an episode would raise its process's peak far above what the episode
itself needs. Each runs instead as ``python -m <module>`` with its job pickled on stdin, and
reports a failure as one line on stderr starting with `FAILED`. A fresh interpreter, not
`multiprocessing`: a spawned worker re-imports the caller's ``__main__``, which a user's script
without a main guard would turn into a loop.
"""

from __future__ import annotations

import pickle
import subprocess
import sys
from typing import Any

FAILED = "failed: "
"""How a step's process starts the sentence of its failure on stderr."""


def start(module: str, job: Any) -> subprocess.Popen:
    """Start ``python -m module`` with `job` pickled on its stdin; `finish` collects it."""
    child = subprocess.Popen([sys.executable, "-m", module], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE)
    assert child.stdin is not None
    child.stdin.write(pickle.dumps(job))
    child.stdin.close()
    child.stdin = None  # sent whole: `communicate` then only reads
    return child


def finish(child: subprocess.Popen, *, timeout: float) -> tuple[bytes, str | None]:
    """Wait for a step started by `start`: (its stdout, None) or (its stdout, why it failed)."""
    try:
        out, err = child.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        child.kill()
        child.communicate()
        return b"", f"it took longer than {timeout:g} s"
    if child.returncode == 0:
        return out, None
    lines = [ln for ln in err.decode(errors="replace").splitlines() if ln.strip()]
    why = next((ln.removeprefix(FAILED) for ln in reversed(lines) if ln.startswith(FAILED)), None)
    return out, why or (lines[-1] if lines else f"exit status {child.returncode}")


def job() -> Any:
    """In a step's process: the job `start` sent."""
    return pickle.loads(sys.stdin.buffer.read())


def fail(sentence: str) -> None:
    """In a step's process: end it with `sentence` as its failure."""
    sys.exit(f"{FAILED}{sentence}")


__all__ = ["FAILED", "fail", "finish", "job", "start"]
