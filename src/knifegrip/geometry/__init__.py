"""geometry layer of knifegrip: the knife's shape, mass, contour γ, pinch and resting pose.

Knife frame (= the MuJoCo body frame of the knife): origin at the heel on the handle's
centre line, x from the butt toward the point, y toward the spine, z normal to the plane of
symmetry Π = {z = 0}. Lengths in [m], masses in [kg]. Imports only `knifegrip.errors`.
"""

from knifegrip.geometry.antipodal import AntipodalFamily, AntipodalPair, AntipodalSet, antipodal_pairs
from knifegrip.geometry.contour import KnifeContour, knife_contour, knife_outline
from knifegrip.geometry.curves import ClosedCurve, CurvePiece, EllipseArc, QuadraticBezier, Segment
from knifegrip.geometry.knife_spec import BladeSpec, HandleSpec, KnifeSpec, load_knife_file
from knifegrip.geometry.library import BUILTIN_KNIVES, resolve_knife
from knifegrip.geometry.mass import MassProperties, mass_properties, part_mass_properties
from knifegrip.geometry.pinch import Pinch, choose_pinch_pair, pinch_at, pinch_pair_at
from knifegrip.geometry.profile import KnifeProfile, handle_end, knife_profile, pivot_point_candidates, point_p0
from knifegrip.geometry.resting import RestingPose, rest_height, resting_pose
from knifegrip.geometry.solids import KnifeSolid, knife_solids

__all__ = [
    "AntipodalFamily",
    "AntipodalPair",
    "AntipodalSet",
    "BUILTIN_KNIVES",
    "BladeSpec",
    "ClosedCurve",
    "CurvePiece",
    "EllipseArc",
    "HandleSpec",
    "KnifeContour",
    "KnifeProfile",
    "KnifeSolid",
    "KnifeSpec",
    "MassProperties",
    "QuadraticBezier",
    "RestingPose",
    "Segment",
    "antipodal_pairs",
    "Pinch",
    "choose_pinch_pair",
    "pinch_at",
    "pinch_pair_at",
    "handle_end",
    "knife_contour",
    "knife_outline",
    "knife_profile",
    "knife_solids",
    "load_knife_file",
    "mass_properties",
    "part_mass_properties",
    "pivot_point_candidates",
    "point_p0",
    "rest_height",
    "resolve_knife",
    "resting_pose",
]
