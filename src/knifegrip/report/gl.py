"""Choosing MuJoCo's offscreen GL backend: EGL, else OSMesa, else no pictures.

MuJoCo reads `MUJOCO_GL` once, when it is first imported, so the choice has to be made before
that and cannot be changed in the same process. The command line sets `MUJOCO_GL=egl` when
there is no display; if an EGL context then cannot be made, :func:`probe` checks OSMesa in a
child process and the command runs again in a child with `MUJOCO_GL=osmesa`.

This module imports no mujoco at module level (the command line imports it first).
"""

from __future__ import annotations

import os
import subprocess
import sys

from knifegrip.errors import InputError

PROBE_SCRIPT = (
    "import mujoco\n"
    "ctx = mujoco.GLContext(8, 8)\n"
    "ctx.make_current()\n"
    "ctx.free()\n"
)
"""Makes and frees an 8 x 8 context with the backend in `MUJOCO_GL`: exit 0 when it works."""

PROBE_TIMEOUT_S = 60.0
"""Longest a probe may take [s] (a hung driver counts as a failure)."""

NO_RENDERING_HINT = "install libegl1 (EGL) or libosmesa6 (OSMesa), or set MUJOCO_GL"


def one_line(err: BaseException | str) -> str:
    """The first non-empty line of an error message, without a trailing full stop."""
    text = str(err) if isinstance(err, str) else f"{type(err).__name__}: {err}"
    lines = [ln.strip() for ln in text.splitlines() if ln.strip()]
    return (lines[0] if lines else text).rstrip(".")


def context_error() -> str | None:
    """Why this process cannot make an offscreen GL context with its backend (None: it can).

    Imports mujoco, so `MUJOCO_GL` must already be set as wanted.
    """
    import mujoco  # noqa: PLC0415 (after MUJOCO_GL is set)

    try:
        ctx = mujoco.GLContext(8, 8)
        ctx.make_current()
        ctx.free()
    except Exception as err:  # noqa: BLE001 (any driver failure means "no context")
        return one_line(err)
    return None


def _child_env(backend: str) -> dict[str, str]:
    env = {**os.environ, "MUJOCO_GL": backend}
    # mujoco's EGL module sets PYOPENGL_PLATFORM=egl in this process; a child on another
    # backend must not inherit it (a value the user chose stays).
    if env.get("PYOPENGL_PLATFORM", "").lower() == "egl" and backend != "egl":
        del env["PYOPENGL_PLATFORM"]
    return env


def probe(backend: str) -> str | None:
    """Why `MUJOCO_GL=backend` cannot make a context, checked in a child process (None: it can)."""
    try:
        done = subprocess.run([sys.executable, "-c", PROBE_SCRIPT], env=_child_env(backend), capture_output=True,
                              text=True, timeout=PROBE_TIMEOUT_S, check=False)
    except (OSError, subprocess.TimeoutExpired) as err:
        return one_line(err)
    if done.returncode == 0:
        return None
    lines = [ln for ln in done.stderr.splitlines() if ln.strip()]
    return one_line(lines[-1] if lines else f"exit status {done.returncode}")


def egl_or_osmesa(argv: list[str], *, required: bool) -> int | None:
    """For a command line that set `MUJOCO_GL=egl` itself: if EGL cannot make a context, run
    `knifegrip argv` again on OSMesa and return its exit status; None to go on in this process
    (EGL works, or neither does and pictures are not `required`).

    Raises:
        InputError: neither EGL nor OSMesa works and pictures are `required` (a video, a render).
    """
    egl = context_error()
    if egl is None:
        return None
    osmesa = probe("osmesa")
    if osmesa is None:
        print(f"knifegrip: EGL offscreen rendering failed ({egl}); running on MUJOCO_GL=osmesa "
              "(software rendering) instead.", file=sys.stderr)
        return rerun_with("osmesa", argv)
    if required:
        raise InputError(f"cannot render offscreen: EGL failed ({egl}) and OSMesa failed ({osmesa}); {NO_RENDERING_HINT}")
    return None


def rerun_with(backend: str, argv: list[str]) -> int:
    """Run `knifegrip argv` again in a child process with `MUJOCO_GL=backend`; its exit status."""
    return subprocess.call([sys.executable, "-m", "knifegrip.cli", *argv], env=_child_env(backend))


__all__ = ["NO_RENDERING_HINT", "context_error", "egl_or_osmesa", "one_line", "probe", "rerun_with"]
