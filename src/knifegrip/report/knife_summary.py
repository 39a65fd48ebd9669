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





def knife_table(rows: list[dict]):
    """A `rich` table of `knife_summary` rows that fits 80 columns: every number with its unit in
    the header, in the knife frame (x butt -> point, y toward the spine, origin at the heel; the
    centre of mass and the pinch lie in the blade's plane, z = 0)."""
    from rich import box  # noqa: PLC0415 (rich is only needed to print)
    from rich.table import Table  # noqa: PLC0415

    table = Table(title="knife frame: x butt -> point, y toward the spine, 0 at the heel",
                  box=box.SIMPLE_HEAD, title_justify="left", pad_edge=False)
    from rich.text import Text  # noqa: PLC0415

    for header in ("knife", "mass\n[g]", "CoM x\n[mm]", "CoM y\n[mm]", "principal inertia\n[kg mm²]",
                   "pinch x\n[mm]", "pinch y\n[mm]"):  # Text: "[g]" is no markup
        table.add_column(Text(header), justify="left" if header == "knife" else "right", no_wrap=True)
    for r in rows:
        (x, y, _), (_, y2, _) = r["antipodal_m"]
        table.add_row(r["name"], f"{1e3 * r['mass_kg']:.1f}", f"{1e3 * r['com_m'][0]:.1f}", f"{1e3 * r['com_m'][1]:.1f}",
                      " ".join(f"{1e6 * v:.0f}" for v in r["principal_inertia_kgm2"]), f"{1e3 * x:.1f}",
                      f"±{1e3 * abs(y - y2) / 2:.1f}")
    return table
__all__ = ["knife_summary", "knife_table"]
