"""The families of constraints and costs of the NLP (eq. 34) and the equations of Hereid et al. 2018 each imposes.

One numbering everywhere: the row of eq. (34) first where there is one, then in parentheses the model
equations it imposes. Kernels take their description and equations from this table (the generated C says them
in each file's header); the keys name the families wherever constraints are grouped by family.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Family:
    key: str
    description: str  # ASCII: it is written into the generated C
    equations: str  # "" where the paper has no equation for it


FAMILIES = {f.key: f for f in (
    Family("collocation", "Hermite-Simpson defects zeta, delta at an interior node", "34a-b (30-31)"),
    Family("dynamics", "constrained dynamics on the PHZD, F_v = 0, at every node", "34c (26, 32)"),
    Family("admissibility", "domain admissibility A_v >= 0 at every node: contact wrenches, unilateral "
                            "conditions, a monotonic phase variable", "34d (5-8, 33)"),
    Family("force_guard", "guard at the last node: the leaving contact's normal force, and with it its whole "
                          "wrench, is 0", "34e-f (12, 46)"),
    Family("edge_guard", "guard at the last node: the normal force on one edge of a sole is 0, the centre of "
                         "pressure at the opposite edge", "34e-f (12, 46)"),
    Family("position_guard", "guard at the last node: a point's position is 0 and crossed in the given "
                             "direction", "34e-f (12, 47)"),
    Family("reset_plastic_impact", "reset map with a plastic impact: q+ = R q-, D(q+) (dq+ - R dq-) = J+^T dF, "
                                   "the impulse dF a variable with admissible components", "34g (37-38)"),
    Family("reset_no_impact", "reset map without impact: q+ = R q-, dq+ = R dq-", "34g (14-15)"),
    Family("initial_conditions", "initial conditions at the first node: eta(q0) = eta_bar, J dq0 = 0, "
                                 "y2 = 0, dy2 = 0", "34h-k (27-28)"),
    Family("parameter_ties", "per-node copies of the domain parameters P = (T, alpha, ...) tied node to node",
           "44-45"),
    Family("cross_domain_ties", "values shared across an edge, last node of v = first node of v+: alpha, v_d, "
                                "theta+-, d, eta_bar", "39-40"),
    Family("torque_squared", "one node's share of the integral of ||u||^2 dt by Simpson's rule", "35-36"),
    Family("cost_of_transport", "one node's share of the mechanical cost of transport by Simpson's rule",
           "49 (35)"),
    Family("distance", "the distance d = x_end - x_start over the cycle that the cost of transport divides by",
           "49"),
    Family("orientation", "a link's orientation (roll, pitch, yaw) within bounds", "50"),
    Family("point_velocity", "a point's velocity within bounds", "51"),
    Family("point_position", "a point's position, in the world or relative to another point, within bounds "
                             "(no equation in the paper)", ""),
    Family("output_value", "a position output's actual value within bounds", "52"),
    Family("average_velocity", "average velocity over the cycle, (p(q_end) - p(q_start)) - v sum_v T_v = 0 "
                               "(no equation in the paper)", ""),
    Family("step_length", "step length over the cycle, p(q_end) - p(q_start) = L, L a runtime bound "
                          "(no equation in the paper)", ""),
)}


def reference(equations: str) -> str:
    """'eq. 49' or 'eqs. 34a-b (30-31)' for a header; '' where the paper has no equation."""
    if not equations:
        return ""
    one = equations.isdigit() or (equations[:-1].isdigit() and equations[-1].isalpha())
    return f"{'eq.' if one else 'eqs.'} {equations}"
