"""Knife description (`KnifeSpec`) and the TOML knife-file loader.

A knife is a blade prism and a handle in one plane of symmetry Π (Xue & Jia, Sec. II,
Fig. 3a). Every length is in [m], every density in [kg/m³]. The models validate each
field and the few cross-field bounds that keep the geometry valid and graspable by the
Shadow Hand; `load_knife_file` turns any failure into one `KnifeFileError` sentence.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from knifegrip.errors import KnifeFileError

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "BladeSpec",
    "HandleSpec",
    "KnifeSpec",
    "load_knife_file",
    "MAX_HANDLE_HEIGHT",
    "MAX_HANDLE_THICKNESS",
    "PINCH_EDGE_CLEARANCE",
]

# The thumb-index pinch of Sec. II-B spans the handle's height h_h in Π. The Shadow Hand's
# thumb and index fingertip pads oppose comfortably up to about 45 mm apart (thumb length
# 102 mm, index knuckle-to-tip 96 mm, shadow_hand.md §4); beyond that the pads meet the
# handle on their rounded caps instead of the pads.
MAX_HANDLE_HEIGHT = 0.045  # [m]
# The power grasp of Sec. III wraps fingers 3-5 (proximal 45 mm + middle 25 mm links)
# around the handle's thickness t_h; above 40 mm the middle phalanges no longer close on it.
MAX_HANDLE_THICKNESS = 0.04  # [m]
# Each pinch contact stays this far from the rounded butt and from the heel
# (pivot_findings.md: a pinch 0.2 mm from an edge let the thumb roll off), so the handle's
# straight part must be at least twice as long.
PINCH_EDGE_CLEARANCE = 0.005  # [m]

# Generous realism bounds: they keep a typo (mm written as m) from building a 20 m knife.
MAX_BLADE_LENGTH = 0.5  # [m]
MAX_BLADE_HEIGHT = 0.15  # [m]
MAX_HANDLE_LENGTH = 0.3  # [m]
MAX_DENSITY = 25_000.0  # [kg/m³], above osmium (22 600)

_CONFIG = ConfigDict(frozen=True, extra="forbid", strict=True, allow_inf_nan=False)


class BladeSpec(BaseModel):
    """Blade: a uniform prism of thickness `thickness` whose spine is straight."""

    model_config = _CONFIG

    length: float = Field(gt=0, le=MAX_BLADE_LENGTH, description="L_b, heel to point along x [m]")
    height: float = Field(gt=0, le=MAX_BLADE_HEIGHT, description="H_b, spine to edge at the heel [m]")
    thickness: float = Field(gt=0, description="t_b, along z [m]")
    tip: Literal["pointed", "square"]
    density: float = Field(default=8000.0, gt=0, le=MAX_DENSITY, description="[kg/m³], steel")


class HandleSpec(BaseModel):
    """Handle: an oval (stadium outline, elliptic section) or a box behind the heel."""

    model_config = _CONFIG

    length: float = Field(gt=0, le=MAX_HANDLE_LENGTH, description="L_h, butt to heel [m]")
    height: float = Field(gt=0, le=MAX_HANDLE_HEIGHT, description="h_h, in Π across the axis [m]")
    thickness: float = Field(gt=0, le=MAX_HANDLE_THICKNESS, description="t_h, along z [m]")
    shape: Literal["oval", "box"]
    density: float = Field(default=600.0, gt=0, le=MAX_DENSITY, description="[kg/m³], wood")


class KnifeSpec(BaseModel):
    """A whole knife: a name, a blade and a handle, in SI units."""

    model_config = _CONFIG

    name: str = Field(pattern=r"^[A-Za-z0-9_-]+$", max_length=64)
    blade: BladeSpec
    handle: HandleSpec

    @model_validator(mode="after")
    def _geometry_is_valid(self) -> KnifeSpec:
        b, h = self.blade, self.handle
        if b.thickness >= h.thickness:
            raise ValueError(
                f"blade.thickness must be smaller than handle.thickness {h.thickness:g} m "
                f"(got {b.thickness:g})"
            )
        if b.thickness >= b.height:
            raise ValueError(
                f"blade.thickness must be smaller than blade.height {b.height:g} m (got {b.thickness:g})"
            )
        butt = h.height / 2 if h.shape == "oval" else 0.0
        min_length = butt + 2 * PINCH_EDGE_CLEARANCE
        if h.length < min_length:
            raise ValueError(
                f"handle.length must be at least {min_length:g} m for {'an oval' if h.shape == 'oval' else 'a box'} handle "
                f"{h.height:g} m high, to leave room for the pinch (got {h.length:g})"
            )
        return self


def load_knife_file(path: str | Path) -> KnifeSpec:
    """Read and validate a TOML knife file (SI units, schema of `KnifeSpec`).

    Raises:
        KnifeFileError: one sentence naming the file and the offending field.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else type(exc).__name__
        raise KnifeFileError(f"knife file {path}: cannot be read ({reason}).") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise KnifeFileError(f"knife file {path}: is not valid TOML ({exc}).") from None
    try:
        return KnifeSpec.model_validate(data)
    except ValidationError as exc:
        raise KnifeFileError(f"knife file {path}: {_describe(exc)}.") from None


def _describe(exc: ValidationError) -> str:
    """The first validation error as a sentence fragment that starts with the field name."""
    err = exc.errors(include_url=False)[0]
    field = ".".join(str(p) for p in err["loc"])
    kind = err["type"]
    got = _show(err.get("input"))
    ctx: dict[str, Any] = err.get("ctx") or {}
    if kind == "missing":
        return f"{field} is missing"
    if kind == "extra_forbidden":
        parent = field.rpartition(".")[0]
        where = f"in [{parent}]" if parent else "at the top level"
        return f"{field} is not a known field {where} (known: {_known_fields(parent)})"
    if kind == "greater_than" and ctx.get("gt") == 0:
        return f"{field} must be positive (got {got})"
    if kind == "greater_than":
        return f"{field} must be greater than {ctx.get('gt')} (got {got})"
    if kind == "less_than_equal":
        why = _LIMIT_REASONS.get(field, "a sanity bound")
        unit = "kg/m³" if field.endswith("density") else "m"
        return f"{field} must be at most {ctx.get('le')} {unit}, {why} (got {got})"
    if kind == "finite_number":
        return f"{field} must be a finite number (got {got})"
    if kind in ("float_type", "float_parsing"):
        return f"{field} must be a number (got {got})"
    if kind in ("string_type",):
        return f"{field} must be a string (got {got})"
    if kind == "literal_error":
        return f"{field} must be {ctx.get('expected')} (got {got})"
    if kind == "string_pattern_mismatch":
        return f"{field} may contain only letters, digits, '-' and '_' (got {got})"
    if kind == "string_too_long":
        return f"{field} must be at most {ctx.get('max_length')} characters long"
    if kind in ("model_type", "dict_type"):
        return f"{field} must be a table (got {got})"
    if kind == "value_error" and not field:
        return str(ctx.get("error", err["msg"]))
    return f"{field or 'file'}: {err['msg']} (got {got})"


_LIMIT_REASONS = {
    "handle.height": "the Shadow Hand's thumb-index pinch aperture",
    "handle.thickness": "the most fingers 3-5 can wrap",
    "blade.density": "above the densest metal",
    "handle.density": "above the densest metal",
}


def _known_fields(section: str) -> str:
    model: type[BaseModel] = {"": KnifeSpec, "blade": BladeSpec, "handle": HandleSpec}.get(
        section, KnifeSpec
    )
    return ", ".join(model.model_fields)


def _show(value: Any) -> str:
    if isinstance(value, dict):
        return "a table"
    if isinstance(value, list):
        return "an array"
    if isinstance(value, bool):
        return str(value).lower()
    return repr(value) if isinstance(value, str) else str(value)
