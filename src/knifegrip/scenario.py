"""The scenario: everything an episode depends on, as one typed, frozen, validated value.

A scenario is the schema of a TOML file (`load_scenario`), of the ``"scenario"`` entry of a
``report.json`` (so a report reruns its own episode) and of a sweep's axes. Every field has a
default; those of the controllers and the timing are the library's own dataclass defaults, so
a missing key means "what `run_pivot` would do anyway". Command-line flags and sweeps change
single fields with `override` and dotted keys (``{"timing.t12": 4.0}``).

Validation is strict: unknown keys, wrong types (``"1.0"`` or ``true`` for a number), NaN, and
out-of-range values are `InputError`s whose message starts with the dotted key. Contact and
gain ranges are those the simulation's own dataclasses check (`ContactSettings`,
`ArmControllerConfig`): the scenario asks them instead of repeating their bounds.
"""

from __future__ import annotations

import json
import math
import re
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import tomli_w
from pydantic import BaseModel, Field, ValidationError, field_validator, model_validator

from knifegrip.errors import InputError
from knifegrip.geometry import KnifeSpec, handle_end, point_p0, resolve_knife
from knifegrip.phases.pivot_settings import PivotSettings
from knifegrip.scenario_sections import (
    ArmScenario,
    FingerScenario,
    GraspScenario,
    KeyedError,
    KnowledgeScenario,
    LimitsScenario,
    OutputsScenario,
    PivotScenario,
    Positive,
    Section,
    SensingScenario,
    TimingScenario,
    domain_check,
)
from knifegrip.world.contact import ContactSettings
from knifegrip.world.scene import BoardGeometry, SceneConfig

PINCH_ORDER = {"auto": ("palm", "search", "fingers"), "search": ("search",), "palm": ("palm",),
               "fingers": ("fingers",)}
"""How `pivot.pinch_family` lets the planner find the pinch: "auto" tries the fixed family "palm",
then searches it (`knifegrip.planning.pinch_search`) where no palm pinch fits, then the fixed
family "fingers" where the search refuses; "search" only searches it, "palm" and "fingers" take
that fixed family."""

BOARD_MARGIN_M = 0.01
"""Closest the knife's footprint may come to the board's edge [m]."""

_CONTACT = ContactSettings()


class Scenario(Section):
    """One episode: the knife and its pose, the contacts, the controllers, the judge, the outputs."""

    knife: str = "chef"
    """A built-in knife name or the path of a knife .toml file."""
    knife_yaw_deg: Annotated[float, Field(ge=-180, le=180)] = 0.0
    """Heading of the knife (butt → point) about world z from world +x [deg]."""
    knife_offset_m: Annotated[tuple[float, float], Field(strict=False)] = (0.0, 0.0)
    """Offset of the knife's middle from the board's centre, world x and y [m]."""
    mu: float = _CONTACT.mu
    """Knife-finger friction coefficient [-]."""
    mu_board: float = _CONTACT.mu_board
    """Knife-board friction coefficient [-]."""
    eta: float = _CONTACT.eta
    """Knife-finger torsional friction coefficient [m]."""
    squeeze_N: Positive | None = None
    """Per-finger squeeze [N]; unset: chosen inside the squeeze window."""
    phases: Literal["pivot", "settle", "grasp", "lift", "all"] = "all"
    """How far the episode runs: settle only; phase 1 (pivot); phase 1 + phase 2 up to the formed
    grasp (grasp: wrap, cage, release attempt, tighten); through lift, present and hold (lift); or
    everything, the disturbance test included when `disturbance` (all, the default)."""
    disturbance: bool = True
    """With phases = "all" and a held knife: the disturbance test after the hold (issue 4, step 8)."""
    seed: Annotated[int, Field(ge=0)] = 0
    """Seed of the sensor models' noise (`sensing`; the ideal profile draws none). The episode is
    deterministic: the same seed gives the same episode."""
    timing: TimingScenario = TimingScenario()
    arm: ArmScenario = ArmScenario()
    fingers: FingerScenario = FingerScenario()
    pivot: PivotScenario = PivotScenario()
    grasp: GraspScenario = GraspScenario()
    limits: LimitsScenario = LimitsScenario()
    sensing: SensingScenario = SensingScenario()
    knowledge: KnowledgeScenario = KnowledgeScenario()
    outputs: OutputsScenario = OutputsScenario()

    @field_validator("knife")
    @classmethod
    def _knife_exists(cls, value: str) -> str:
        try:
            resolve_knife(value)
        except InputError as err:
            raise ValueError(str(err).rstrip(".")) from None
        return value

    @model_validator(mode="after")
    def _contact_and_board(self) -> Scenario:
        for key in ("mu", "mu_board", "eta"):
            domain_check(lambda: ContactSettings(**{key: getattr(self, key)}), key)
        _check_on_board(self)
        return self

    # -- what the simulation takes -------------------------------------------------------
    def knife_spec(self) -> KnifeSpec:
        return resolve_knife(self.knife)

    def contact(self) -> ContactSettings:
        return ContactSettings(mu=self.mu, mu_board=self.mu_board, eta=self.eta)

    def scene_config(self) -> SceneConfig:
        return SceneConfig(knife=self.knife_spec(), contact=self.contact(), knife_yaw_deg=self.knife_yaw_deg,
                           knife_offset_m=self.knife_offset_m)

    def pivot_settings(self) -> PivotSettings:
        return PivotSettings(squeeze=self.squeeze_N, phi_deg=self.pivot.phi_deg,
                             psi_overshoot_deg=self.pivot.psi_overshoot_deg,
                             behind_heel_fraction=self.pivot.behind_heel_fraction, kappa=self.pivot.kappa,
                             steer_kp=self.pivot.steer_kp, steer_ki_per_newton=self.pivot.steer_ki_per_newton,
                             steer_ki_min=self.pivot.steer_ki_min, seat_deg=self.pivot.seat_deg,
                             pinch_families=PINCH_ORDER[self.pivot.pinch_family],
                             timing=self.timing.to_timing(), finger_gains=self.fingers.to_gains(),
                             arm=self.arm.to_config(), sensing=self.sensing.to_settings(),
                             knowledge=self.knowledge.to_knowledge(), seed=self.seed)


def _check_on_board(s: Scenario, board: BoardGeometry = BoardGeometry()) -> None:
    """The knife's outline (its bounding box in the knife's plane, which lies on the board)
    stays on the board, `BOARD_MARGIN_M` from every edge."""
    spec = resolve_knife(s.knife)
    point, butt = point_p0(spec)[:2], handle_end(spec)[:2]
    spine = spec.handle.height / 2
    y0, y1 = min(-spine, spine - spec.blade.height), spine  # y points to the spine
    middle = (point + butt) / 2  # what the offset places (`knifegrip.world.scene.knife_placement`)
    corners = np.array([[x, y] for x in (butt[0], point[0]) for y in (y0, y1)]) - middle
    yaw = math.radians(s.knife_yaw_deg)
    turn = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
    reach = np.abs(corners @ turn.T + s.knife_offset_m).max(axis=0) + BOARD_MARGIN_M
    over = reach - np.array(board.size[:2]) / 2
    if np.any(over > 0):
        axis = "xy"[int(np.argmax(over))]
        raise KeyedError(
            "knife_offset_m",
            f"the {spec.name} knife at yaw {s.knife_yaw_deg:g}° and offset {tuple(s.knife_offset_m)} m "
            f"reaches {1000 * float(over.max()):.0f} mm past the usable board along {axis} "
            f"(board {board.size[0]:g} x {board.size[1]:g} m, {1000 * BOARD_MARGIN_M:.0f} mm margin)",
        )


# -- reading and writing ---------------------------------------------------------------------

_SECTIONS: dict[str, type[BaseModel]] = {
    "timing": TimingScenario, "arm": ArmScenario, "fingers": FingerScenario,
    "pivot": PivotScenario, "grasp": GraspScenario, "limits": LimitsScenario, "sensing": SensingScenario,
    "knowledge": KnowledgeScenario, "outputs": OutputsScenario,
}


def scenario_from_mapping(data: Mapping[str, Any], *, source: str = "scenario") -> Scenario:
    """Validate a mapping (a parsed TOML file, a report's ``"scenario"``) into a `Scenario`.

    Raises:
        InputError: one sentence that starts with `source` and the dotted key at fault.
    """
    if not isinstance(data, Mapping):
        raise InputError(f"{source}: must be a table of keys (got {type(data).__name__}).")
    try:
        return Scenario.model_validate(dict(data))
    except ValidationError as exc:
        raise InputError(f"{source}: {_describe(exc)}.") from None


def _describe(exc: ValidationError) -> str:
    """The first validation error as '<dotted key> <what is wrong> (got <value>)'."""
    err = exc.errors(include_url=False)[0]
    cause = (err.get("ctx") or {}).get("error")
    loc = [str(p) for p in err["loc"]]
    if isinstance(cause, KeyedError):
        loc.append(cause.key)
    key = ".".join(loc) or "scenario"
    kind, got = err["type"], err.get("input")
    if loc and loc[-1].isdigit():  # an item of an array: name the array
        key = key.rpartition(".")[0]
        if kind == "missing":
            return f"{key} has too few items"
    if kind == "extra_forbidden":
        section = _SECTIONS.get(loc[0], Scenario) if len(loc) > 1 else Scenario
        return f"{key} is not a known key (known here: {', '.join(section.model_fields)})"
    if kind == "value_error":
        message = str(cause) if cause is not None else err["msg"]
        leaf = loc[-1] if loc else ""
        # the simulation's checks start with the field's own name: put the dotted key there
        return key + message[len(leaf):] if leaf and message.startswith(leaf + " ") else f"{key}: {message}"
    if kind == "too_long":
        return f"{key} has too many items (at most {err['ctx']['max_length']})"
    if kind == "finite_number":
        return f"{key} must be a finite number (got {got})"
    msg = err["msg"].removeprefix("Input should be ").removeprefix("Value error, ")
    return f"{key} should be {msg} (got {_show(got)})"


def _show(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value) if isinstance(value, str) else str(value)


def load_scenario(path: str | Path) -> Scenario:
    """Read a scenario: a ``.toml`` scenario file or a ``report.json`` (its ``"scenario"``).

    A relative knife-file path in a scenario file is taken relative to that file.

    Raises:
        InputError: the file cannot be read or parsed, or the scenario is invalid (the message
            names the file and the dotted key).
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise InputError(f"scenario {path}: cannot be read ({reason}).") from None
    if path.suffix.lower() == ".json":
        try:
            report = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(f"scenario {path}: is not valid JSON ({exc}).") from None
        if not isinstance(report, dict) or "scenario" not in report:
            raise InputError(f"scenario {path}: a report.json must have a \"scenario\" entry (this one has none).")
        data = report["scenario"]
    else:
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"scenario {path}: is not valid TOML ({exc}).") from None
        data = _knife_relative_to(data, path.parent)
    return scenario_from_mapping(data, source=f"scenario {path}")


def _knife_relative_to(data: dict, folder: Path) -> dict:
    knife = data.get("knife")
    if isinstance(knife, str) and knife.lower().endswith(".toml") and not Path(knife).is_absolute():
        return {**data, "knife": str((folder / knife).resolve())}
    return data


def scenario_to_toml(s: Scenario) -> str:
    """The whole scenario as TOML, defaults included, that `load_scenario` reads back equal.

    TOML has no null: an unset optional key (``squeeze_N``, ``pivot.behind_heel_fraction``) is
    left out, and a comment at the top says so."""
    data = _drop_none(s.model_dump(mode="json"))
    unset = [k for k in _dotted_keys(s.model_dump(mode="json")) if _get(data, k) is _MISSING]
    head = "# knifegrip scenario (SI units, angles in degrees); `knifegrip run --config FILE`\n"
    if unset:
        head += f"# unset (chosen by the episode): {', '.join(unset)}\n"
    return head + "\n" + _ARRAY.sub(_one_line,
                                      tomli_w.dumps(data))


_ARRAY = re.compile(r"\[\n((?:[ ]+[^\n\[\]{}\"]+,\n)+)\]")
"""A multi-line array of numbers as tomli-w writes it (one item a line), to be put on one line."""


def _one_line(match: re.Match) -> str:
    return "[" + ", ".join(item.strip().rstrip(",") for item in match.group(1).splitlines()) + "]"


_MISSING = object()


def _drop_none(d: dict) -> dict:
    return {k: _drop_none(v) if isinstance(v, dict) else v for k, v in d.items() if v is not None}


def _dotted_keys(d: Mapping, prefix: str = "") -> list[str]:
    keys = []
    for k, v in d.items():
        keys += _dotted_keys(v, f"{prefix}{k}.") if isinstance(v, Mapping) else [f"{prefix}{k}"]
    return keys


def _get(d: Mapping, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, Mapping) or part not in d:
            return _MISSING
        d = d[part]
    return d


def override(s: Scenario, changes: Mapping[str, object], *, source: str = "override") -> Scenario:
    """A copy of `s` with the fields at the dotted keys replaced (validated like a file).

    Raises:
        InputError: an unknown key, a wrong type or an out-of-range value (named by its key).
    """
    data = s.model_dump()
    for dotted, value in changes.items():
        *path, leaf = dotted.split(".")
        node = data
        for depth, part in enumerate(path):
            if not isinstance(node.get(part), dict):
                known = ", ".join(node) if isinstance(node, dict) else ""
                where = ".".join(path[: depth + 1])
                raise InputError(f"{source}: {where} is not a known section (known here: {known}).")
            node = node[part]
        node[leaf] = value
    return scenario_from_mapping(data, source=source)


def parse_assignment(item: str) -> tuple[str, object]:
    """``KEY=VALUE`` with VALUE read as a TOML value (``4.0``, ``true``, ``[0.01, 0]``) or else a string."""
    key, sep, text = item.partition("=")
    if not sep or not key.strip():
        raise InputError(f"--set {item!r}: expected KEY=VALUE, e.g. --set timing.t12=4.0.")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    return key.strip(), value


__all__ = [
    "BOARD_MARGIN_M",
    "PINCH_ORDER",
    "Scenario",
    "load_scenario",
    "override",
    "parse_assignment",
    "scenario_from_mapping",
    "scenario_to_toml",
]
