"""MuJoCo's warnings as Python log records instead of a MUJOCO_LOG.TXT in the working directory.

MuJoCo's default warning handler prints each warning to stdout and appends it to MUJOCO_LOG.TXT
in the current directory: a diverging simulation (a disturbance trial, a sweep run) leaves that
file wherever the command ran, and its stdout line breaks ``knifegrip run --json``. The handler
installed here logs the warning on `LOGGER` at WARNING level instead (without a configured
logging handler Python prints it to stderr). Episodes still count MuJoCo's warnings from
``MjData.warning`` (`knifegrip.world.scene.warning_count`), which no handler changes.
"""

from __future__ import annotations

import logging

LOGGER = logging.getLogger("knifegrip.mujoco")
"""Where MuJoCo's warnings go once `route_mujoco_warnings` ran."""


def log_mujoco_warning(message: str) -> None:
    """The warning handler: one WARNING record on `LOGGER` (never raises into MuJoCo)."""
    LOGGER.warning("MuJoCo warning: %s", message)


def route_mujoco_warnings(*, quiet: bool = False) -> None:
    """Send MuJoCo's warnings of this process to `LOGGER` (``mujoco.set_mju_user_warning``).

    Args:
        quiet: also keep them off stderr when logging is not configured (a NullHandler on
            `LOGGER`, for ``--quiet``); configured handlers still receive them.
    """
    import mujoco  # noqa: PLC0415 (after the GL backend is chosen: see knifegrip.cli)

    mujoco.set_mju_user_warning(log_mujoco_warning)
    if quiet and not any(isinstance(h, logging.NullHandler) for h in LOGGER.handlers):
        LOGGER.addHandler(logging.NullHandler())


__all__ = ["LOGGER", "log_mujoco_warning", "route_mujoco_warnings"]
