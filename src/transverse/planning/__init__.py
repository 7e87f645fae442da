"""Planning among obstacles (section 6): maps, geometric planning, the closed-loop
approximation of a plan, independent collision checks, and OMPL's nonholonomic planners for
comparison."""

from .approximate import PlanResult, footprint_radius, plan
from .curves import RoundedPath
from .geometric import PLANNERS, GeometricPlan, path_is_free, plan_path
from .maps import Map
from .nonholonomic import NonholonomicPlan, count_cusps, plan_nonholonomic
from .timing import timed_reference
from .verify import Verification, footprint_clearance, verify_motion

__all__ = ["PLANNERS", "GeometricPlan", "Map", "NonholonomicPlan", "PlanResult",
           "RoundedPath", "Verification", "count_cusps", "footprint_clearance",
           "footprint_radius", "path_is_free", "plan", "plan_nonholonomic", "plan_path",
           "timed_reference", "verify_motion"]
