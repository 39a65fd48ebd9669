"""One knife's mass properties and chosen antipodal pinch, as plain JSON data."""

from __future__ import annotations

from knifegrip.geometry import KnifeSpec, choose_pinch_pair, handle_end, mass_properties


def knife_summary(spec: KnifeSpec) -> dict:
    """Mass [kg], centre of mass [m], inertia [kg m²] at the centre of mass, principal moments,
    the antipodal pinch p1, p2 [m] and the butt end [m], all in the knife frame; and the shape."""
    props = mass_properties(spec)
    pair = choose_pinch_pair(spec)
    moments, _ = props.principal()
    return {
        "name": spec.name,
        "mass_kg": props.mass,
        "com_m": props.com.tolist(),
        "inertia_kgm2": props.inertia.tolist(),
        "principal_inertia_kgm2": moments.tolist(),
        "antipodal_m": [[*pair.p1.tolist(), 0.0], [*pair.p2.tolist(), 0.0]],
        "handle_end_m": handle_end(spec).tolist(),
        "blade": spec.blade.model_dump(),
        "handle": spec.handle.model_dump(),
    }


__all__ = ["knife_summary"]
