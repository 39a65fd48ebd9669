"""Built-in knives with realistic dimensions, and `resolve_knife` (built-in name or TOML file).

Dimensions follow /work/shared/reference/knives.md (sources [K#] there). The blade is
modelled as a uniform steel prism, so its thickness is a mean over the grind, not the
spine thickness. Handles of knives with a steel tang get an *effective* density (wood or
resin scales plus the tang, mass / volume), which puts the balance point near the heel as
on the real knives [K8][K9].
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType
from typing import Mapping

from knifegrip.errors import UnknownKnifeError
from knifegrip.geometry.knife_spec import BladeSpec, HandleSpec, KnifeSpec, load_knife_file

__all__ = ["BUILTIN_KNIVES", "resolve_knife"]


def _knife(name: str, blade: dict[str, object], handle: dict[str, object]) -> KnifeSpec:
    return KnifeSpec(name=name, blade=BladeSpec(**blade), handle=HandleSpec(**handle))


# Full tang: 2.5 mm steel tang under ~40 % of the handle volume plus wood ≈ 1400 kg/m³.
_FULL_TANG = 1400.0
# Hidden (stick) tang in a wooden or plastic handle.
_HIDDEN_TANG = 900.0

_KNIVES = (
    # Western chef's knife, "8 in": 200 mm blade, ~45 mm at the heel [K1][K3], 133 mm handle
    # [K6]; ≈ 0.21 kg, in the 170-255 g range of [K5][K6][K7].
    _knife(
        "chef",
        dict(length=0.200, height=0.045, thickness=0.0025, tip="pointed"),
        dict(length=0.130, height=0.026, thickness=0.020, shape="oval", density=_FULL_TANG),
    ),
    # Santoku: 170 mm blade [K12][K13], ~46 mm high, thin (3 mm at the spine [K14]), 133 mm
    # handle [K6]; the sheepsfoot point is approximated by the pointed profile. ≈ 0.19 kg [K6].
    _knife(
        "santoku",
        dict(length=0.170, height=0.046, thickness=0.0022, tip="pointed"),
        dict(length=0.130, height=0.025, thickness=0.020, shape="oval", density=_FULL_TANG),
    ),
    # Paring: 100 mm blade (3-4 in [K16]) on a small round 95 mm handle. Adjusted so that it
    # rests stably on its point (profile.py): the earlier 90 mm blade on a 100 mm, 900 kg/m³
    # handle put the centre of mass 7 mm behind the heel (it lay on its handle, point 7 mm up);
    # a 28 mm high blade (the tall end for paring knives) on a round 19 × 19 mm handle of
    # 800 kg/m³ (hidden tang, lighter wood) puts it 2 mm ahead of the heel, 1.7 mm below the
    # axis, and a round section lets the knife roll onto its edge (support margin 1.4 mm).
    _knife(
        "paring",
        dict(length=0.100, height=0.028, thickness=0.0018, tip="pointed"),
        dict(length=0.095, height=0.019, thickness=0.019, shape="oval", density=800.0),
    ),
    # Utility / petty: 130 mm blade (4-7 in [K19]), between paring and chef in height. A
    # 32 mm blade on a near-round 21 × 20 mm handle: the earlier 28 mm blade on a flatter
    # 23 × 18 mm handle kept the centre of mass 0.5 mm below the axis, too little to roll the
    # knife onto its edge, and it rocked on its handle and point (margin 0.1 mm; now 1.4 mm).
    _knife(
        "utility",
        dict(length=0.130, height=0.032, thickness=0.0020, tip="pointed"),
        dict(length=0.110, height=0.021, thickness=0.020, shape="oval", density=_HIDDEN_TANG),
    ),
    # Bread: 230 mm ("usually about 9 in" [K22]), blunt tip modelled as square [K22].
    _knife(
        "bread",
        dict(length=0.230, height=0.032, thickness=0.0022, tip="square"),
        dict(length=0.125, height=0.025, thickness=0.020, shape="oval", density=_FULL_TANG),
    ),
    # Chinese cleaver (caidao): 200 × 90 mm blade [K26][K27], rectangular [K28], wooden
    # box-like handle; ≈ 0.34 kg, the "12 oz" class of [K27]. Exactly two boxes.
    _knife(
        "cleaver",
        dict(length=0.200, height=0.090, thickness=0.0020, tip="square"),
        dict(length=0.115, height=0.028, thickness=0.024, shape="box", density=700.0),
    ),
    # Nakiri: 170 mm [K29][K30], ~50 mm high (*estimate*), squared tip, wa (oval) handle
    # with a hidden tang.
    _knife(
        "nakiri",
        dict(length=0.170, height=0.050, thickness=0.0020, tip="square"),
        dict(length=0.130, height=0.025, thickness=0.020, shape="oval", density=_HIDDEN_TANG),
    ),
)

BUILTIN_KNIVES: Mapping[str, KnifeSpec] = MappingProxyType({k.name: k for k in _KNIVES})
"""The built-in knives by name (read-only)."""


def resolve_knife(name_or_path: str) -> KnifeSpec:
    """A built-in knife by name, or a knife file (a path ending in .toml or an existing file).

    Raises:
        KnifeFileError: the file cannot be read or is invalid.
        UnknownKnifeError: not a file and not a built-in name (the message lists the names).
    """
    path = Path(name_or_path)
    if name_or_path.lower().endswith(".toml") or path.is_file():
        return load_knife_file(path)
    try:
        return BUILTIN_KNIVES[name_or_path]
    except KeyError:
        names = ", ".join(sorted(BUILTIN_KNIVES))
        raise UnknownKnifeError(
            f"unknown knife {name_or_path!r}: use a .toml knife file or one of {names}."
        ) from None
