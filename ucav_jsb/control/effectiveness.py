"""The control-effectiveness matrix B from the onboard model: each surface's roll, pitch and
yaw moment per radian (N m/rad) at the flight condition the flight computer measures.

Where B comes from, and why this way. The aircraft XML is the design aerodynamics: every
surface's moment is a ``<function>`` in an ``<axis name="ROLL|PITCH|YAW">`` of
``<aerodynamics>``, typically a ``<product>`` of ``aero/qbar-psf``, ``metrics/Sw-sqft``,
``metrics/bw-ft`` (or ``cbarw-ft``), the surface's position, its effectiveness, a Mach or
alpha table and a constant. This module parses those functions itself (as ``aircraft.py``
parses the hinge tables for the detector) and evaluates them with a small interpreter over
what the flight computer knows: q-bar (from its ISA and measured airspeed, or its pitot),
Mach, alpha and beta from its air data, the surfaces' measured positions, the ``<metrics>``,
and effectiveness 1 (the design surface; a diagnosed loss scales B's column outside). The
alternative, tabulating B offline from JSBSim's own model at a grid of trims, was not taken:
it would ask the truth side what the onboard side is meant to know by itself, a new aircraft
would need its grid trimmed before it could fly, and a trim grid interpolates where the
functions are exact. The interpreter works for any aircraft whose surface terms use the
elements below; one that uses something else is refused by name, at load.

What the interpreter knows. Elements: ``product``, ``sum``, ``difference``, ``quotient``,
``max``, ``min``, ``abs``, ``pow``, ``sqrt``, ``sin``, ``cos``, ``tan``, ``value``/``v``,
``property``/``p`` (a leading ``-`` negates) and ``table``/``t`` (one or two independent
variables, linear interpolation held at the ends, as JSBSim's). Properties: ``aero/qbar-psf``,
``velocities/mach``, ``aero/alpha-rad|deg``, ``aero/beta-rad|deg``, ``aero/mag-beta-rad|deg``,
the ``metrics/`` of the XML's ``<metrics>``, each surface's ``position_rad`` and
``effectiveness`` (from ``surfaces.yaml``), any ``<function name=...>`` of the XML (inlined,
evaluated once per call however many terms use it), and an FCS ``<pure_gain>`` of a known
property (a ``-pos-deg`` conversion). A term in an axis that depends on no surface is not
evaluated at all; one that depends on a surface and on anything else is an error.

B is the derivative of the moments with respect to each surface's position, computed exactly
by forward-mode differentiation through the interpreter (each node carries its value and its
gradient over the n surfaces). For the terms linear in deflection that is their coefficient
product; for a table over the deflection (a drag rudder's) it is the slope of the segment the
deflection is in, and at a breakpoint the slope of the segment above it (the side a positive
deflection enters). So B is local: pass the surfaces' positions when a surface's effect is
not linear.

Moments are about the centre of gravity, as JSBSim reports them: when the XML's aerodynamic
reference point (AERORP) is not at the design CG (the empty CG, the tanks' initial contents
and the point masses of the XML, weighted), the surfaces' terms in the force axes (LIFT, DRAG,
SIDE in wind axes beside LIFT and DRAG; X, Y, Z, or AXIAL, SIDE, NORMAL in body axes) add
``r x F``, the wind-axis forces turned to body axes by alpha and beta. Where the two points
coincide (both shipped aircraft) the force axes are not evaluated.

Per step (the lockstep's use). The evaluation is one compiled call over a flat program
(nodes in evaluation order): ``ce.at(qbar_pa, mach, alpha_rad, beta_rad, positions_rad,
out=b)`` with ``b`` a float64 3 x n array made once and ``positions_rad`` a float64 array of
n writes B in place, allocating nothing; ``scripts/bench_allocation.py`` times it
(``b_matrix_us_per_call``, about one and a half allocations' worth). B moves with q-bar and
Mach; in the shipped aircraft also with alpha (the flying wing's elevon adverse yaw, in
proportion to its CL) and, for the flying wing's drag rudders, with beta and their own
deflection (tables). All of these change over tenths of a second, so a scheduled rate (every
20 ms) serves as well as every step at a twentieth of the cost; pass the measured or
commanded positions so a table's slope is the one the surface sits on. ``qbar_pa`` and
``mach`` are the flight computer's own (its ISA and air data or pitot), never the plant's.
``controllability(...)`` (or ``controllability_of(b, ...)`` for a B the diagnosis has
changed) says which surfaces move which axis and the rank, and its ``check()`` raises
``EffectivenessError`` naming the XML and the axis nothing moves.

For other onboard users of the same model (the motion detector's moment equation), the parse
and the interpreter are public: ``moment_terms(aircraft_dir, extra_inputs)`` gives every term
of the moment axes, surface or not, as a ``Program`` with each term's axis, name, the input
slots it depends on and anything it uses that the interpreter lacks, and ``run_nodes`` is the
compiled interpreter a kernel inlines; ``design_masses``, ``design_cg_in`` and
``location_in`` read the mass balance the design CG comes from.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np
from numba import njit

from ..aircraft import AircraftError, read_manifest
from ..units import FT_TO_M, FTLBF_TO_NM, KG_TO_LB, PSF_TO_PA, RAD_TO_DEG

_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


class EffectivenessError(AircraftError):
    """The aircraft's surface terms use something the onboard model cannot evaluate."""


# --- the program --------------------------------------------------------------------------
# operations of a node
OP_CONST = 0
OP_INPUT = 1
OP_SUM = 2
OP_PRODUCT = 3
OP_DIFFERENCE = 4
OP_QUOTIENT = 5
OP_MAX = 6
OP_MIN = 7
OP_ABS = 8
OP_POW = 9
OP_SQRT = 10
OP_SIN = 11
OP_COS = 12
OP_TAN = 13
OP_TABLE = 14

# the flight-state inputs, then one input per surface position
IN_QBAR_PSF = 0
IN_MACH = 1
IN_ALPHA_RAD = 2
IN_BETA_RAD = 3
N_FLIGHT_INPUTS = 4

# where a term's value goes: moments (body axes, about the aerodynamic reference point),
# forces in wind axes, forces in body axes
AX_ROLL = 0
AX_PITCH = 1
AX_YAW = 2
AX_DRAG = 3
AX_SIDE = 4
AX_LIFT = 5
AX_X = 6
AX_Y = 7
AX_Z = 8
N_AXES_OUT = 9
MOMENT_AXES = {"ROLL": AX_ROLL, "PITCH": AX_PITCH, "YAW": AX_YAW}
# name -> (output axis, sign): AXIAL and NORMAL are -X and -Z
FORCE_AXES = {"DRAG": (AX_DRAG, 1.0), "SIDE": (AX_SIDE, 1.0), "LIFT": (AX_LIFT, 1.0),
              "X": (AX_X, 1.0), "Y": (AX_Y, 1.0), "Z": (AX_Z, 1.0),
              "AXIAL": (AX_X, -1.0), "NORMAL": (AX_Z, -1.0)}

_UNARY = {"abs": OP_ABS, "sqrt": OP_SQRT, "sin": OP_SIN, "cos": OP_COS, "tan": OP_TAN}
_NARY = {"sum": OP_SUM, "product": OP_PRODUCT, "difference": OP_DIFFERENCE,
         "max": OP_MAX, "min": OP_MIN}
_BINARY = {"quotient": OP_QUOTIENT, "pow": OP_POW}
SUPPORTED_ELEMENTS = ("value", "v", "property", "p", "table", "t", *_NARY, *_BINARY,
                      *_UNARY)

_FT_PER = {"FT": 1.0, "M": 1.0 / FT_TO_M, "IN": 1.0 / 12.0, "CM": 0.01 / FT_TO_M,
           "MM": 0.001 / FT_TO_M}
_FT2_PER = {"FT2": 1.0, "M2": 1.0 / FT_TO_M**2, "IN2": 1.0 / 144.0}
_LB_PER = {"LBS": 1.0, "LB": 1.0, "KG": KG_TO_LB}
_PSF_PER_PA = 1.0 / PSF_TO_PA


class Program(NamedTuple):
    """The surface terms as a flat program for ``_evaluate``. Node k: operation ``op[k]``,
    constant ``const[k]`` (OP_CONST), input slot or table index ``arg[k]``, children
    ``kids[kid_start[k] : kid_start[k] + kid_count[k]]`` (earlier nodes). Table t: row
    breakpoints ``keys[row_start[t] : + n_rows[t]]``, column breakpoints
    ``keys[col_start[t] : + n_cols[t]]`` (n_cols 0 for a one-variable table), values
    ``table_data[data_start[t] :]`` row-major. Term i: its root node ``term_root[i]`` and the
    axis it adds to, ``term_axis[i]`` (AX_*)."""

    op: np.ndarray
    const: np.ndarray
    arg: np.ndarray
    kid_start: np.ndarray
    kid_count: np.ndarray
    kids: np.ndarray
    row_start: np.ndarray
    n_rows: np.ndarray
    col_start: np.ndarray
    n_cols: np.ndarray
    data_start: np.ndarray
    keys: np.ndarray
    table_data: np.ndarray
    term_root: np.ndarray
    term_axis: np.ndarray


# --- the compiled interpreter ---------------------------------------------------------------

@njit(**_JIT, inline="always")
def _segment(keys, start, count, x):
    """(lower breakpoint's index, the next one's, fraction in [0, 1], d fraction/dx) of x in
    the breakpoints ``keys[start : start + count]``: held at the ends (slope 0 there), and at
    a breakpoint the segment above it."""
    last = start + count - 1
    if count == 1:
        return start, start, 0.0, 0.0
    if x < keys[start]:
        return start, start + 1, 0.0, 0.0
    if x >= keys[last]:
        return last - 1, last, 1.0, 0.0
    i = start
    while keys[i + 1] <= x:
        i += 1
    inv = 1.0 / (keys[i + 1] - keys[i])
    return i, i + 1, (x - keys[i]) * inv, inv


@njit(**_JIT, inline="always")
def run_nodes(op, const, arg, kid_start, kid_count, kids, row_start, n_rows, col_start,
              n_cols, data_start, keys, table_data, inputs, n_surfaces, val, grad):
    """Every node's value ``val`` (nodes) and gradient ``grad`` (nodes x n_surfaces) over the
    input slots after the flight inputs, in the program's order (children before parents),
    from ``inputs`` (N_FLIGHT_INPUTS flight inputs, then ``n_surfaces`` slots: the surface
    positions and any further inputs of ``moment_terms``).

    The public entry to the compiled interpreter, for a kernel that evaluates a ``Program``
    inside its own loop (``inline="always"``: it compiles into its caller). The first
    thirteen arguments are the ``Program``'s fields in its order, up to ``table_data``."""
    n_nodes = op.shape[0]
    for k in range(n_nodes):
        o = op[k]
        first = kid_start[k]
        count = kid_count[k]
        g = grad[k]
        if o == OP_CONST:
            val[k] = const[k]
            g[:] = 0.0
        elif o == OP_INPUT:
            slot = arg[k]
            val[k] = inputs[slot]
            g[:] = 0.0
            if slot >= N_FLIGHT_INPUTS:
                g[slot - N_FLIGHT_INPUTS] = 1.0
        elif o == OP_SUM or o == OP_DIFFERENCE:
            c = kids[first]
            val[k] = val[c]
            g[:] = grad[c]
            sign = -1.0 if o == OP_DIFFERENCE else 1.0
            for q in range(first + 1, first + count):
                c = kids[q]
                val[k] += sign * val[c]
                for j in range(n_surfaces):
                    g[j] += sign * grad[c, j]
        elif o == OP_PRODUCT:
            c = kids[first]
            val[k] = val[c]
            g[:] = grad[c]
            for q in range(first + 1, first + count):
                c = kids[q]
                for j in range(n_surfaces):
                    g[j] = g[j] * val[c] + val[k] * grad[c, j]
                val[k] *= val[c]
        elif o == OP_MAX or o == OP_MIN:
            # the first of equal children wins, as in JSBSim
            best = kids[first]
            for q in range(first + 1, first + count):
                c = kids[q]
                if (o == OP_MAX and val[c] > val[best]) or (o == OP_MIN and val[c] < val[best]):
                    best = c
            val[k] = val[best]
            g[:] = grad[best]
        elif o == OP_QUOTIENT:
            a, b = kids[first], kids[first + 1]
            val[k] = val[a] / val[b]
            for j in range(n_surfaces):
                g[j] = (grad[a, j] - val[k] * grad[b, j]) / val[b]
        elif o == OP_POW:
            a, b = kids[first], kids[first + 1]
            val[k] = val[a] ** val[b]
            for j in range(n_surfaces):
                d = 0.0
                if grad[a, j] != 0.0:
                    d += val[b] * val[a] ** (val[b] - 1.0) * grad[a, j]
                if grad[b, j] != 0.0:
                    d += val[k] * math.log(val[a]) * grad[b, j]
                g[j] = d
        elif o == OP_TABLE:
            t = arg[k]
            x = val[kids[first]]
            r0, r1, rf, rinv = _segment(keys, row_start[t], n_rows[t], x)
            r0 -= row_start[t]
            r1 -= row_start[t]
            base = data_start[t]
            gx = grad[kids[first]]
            if count == 1:
                d0, d1 = table_data[base + r0], table_data[base + r1]
                val[k] = d0 + rf * (d1 - d0)
                slope = (d1 - d0) * rinv
                for j in range(n_surfaces):
                    g[j] = slope * gx[j]
            else:
                nc = n_cols[t]
                y = val[kids[first + 1]]
                gy = grad[kids[first + 1]]
                c0, c1, cf, cinv = _segment(keys, col_start[t], nc, y)
                c0 -= col_start[t]
                c1 -= col_start[t]
                d00 = table_data[base + r0 * nc + c0]
                d10 = table_data[base + r1 * nc + c0]
                d01 = table_data[base + r0 * nc + c1]
                d11 = table_data[base + r1 * nc + c1]
                low = d00 + rf * (d10 - d00)
                high = d01 + rf * (d11 - d01)
                val[k] = low + cf * (high - low)
                slope_x = ((1.0 - cf) * (d10 - d00) + cf * (d11 - d01)) * rinv
                slope_y = (high - low) * cinv
                for j in range(n_surfaces):
                    g[j] = slope_x * gx[j] + slope_y * gy[j]
        else:
            c = kids[first]
            x = val[c]
            if o == OP_ABS:
                val[k] = abs(x)
                d = -1.0 if x < 0.0 else 1.0
            elif o == OP_SQRT:
                val[k] = math.sqrt(x)
                d = 0.5 / val[k]
            elif o == OP_SIN:
                val[k] = math.sin(x)
                d = math.cos(x)
            elif o == OP_COS:
                val[k] = math.cos(x)
                d = -math.sin(x)
            else:
                val[k] = math.tan(x)
                d = 1.0 / math.cos(x) ** 2
            for j in range(n_surfaces):
                g[j] = d * grad[c, j]



@njit(**_JIT, inline="always")
def _sum_about_cg(term_root, term_axis, val, grad, n_surfaces, alpha_rad, beta_rad, arm_ft,
                  nm_per_ftlbf, sums, sums_grad, moment_nm, b_nm):
    """The terms summed by axis (``sums``, ``sums_grad``: rows AX_*), the force axes' moment
    ``r x F`` about the CG added, in N m: ``moment_nm`` (3) and ``b_nm`` (3 x n)."""
    sums[:] = 0.0
    sums_grad[:, :] = 0.0
    for i in range(term_root.shape[0]):
        r = term_root[i]
        ax = term_axis[i]
        sums[ax] += val[r]
        for j in range(n_surfaces):
            sums_grad[ax, j] += grad[r, j]
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    cb, sb = math.cos(beta_rad), math.sin(beta_rad)
    for col in range(n_surfaces + 1):
        # col < n: a surface's derivative; col == n: the values
        f = sums_grad[:, col] if col < n_surfaces else sums
        # wind axes (-D, Y, -L) to body axes, plus the body-axis forces
        fx = -ca * cb * f[AX_DRAG] - ca * sb * f[AX_SIDE] + sa * f[AX_LIFT] + f[AX_X]
        fy = -sb * f[AX_DRAG] + cb * f[AX_SIDE] + f[AX_Y]
        fz = -sa * cb * f[AX_DRAG] - sa * sb * f[AX_SIDE] - ca * f[AX_LIFT] + f[AX_Z]
        mx = (f[AX_ROLL] + arm_ft[1] * fz - arm_ft[2] * fy) * nm_per_ftlbf
        my = (f[AX_PITCH] + arm_ft[2] * fx - arm_ft[0] * fz) * nm_per_ftlbf
        mz = (f[AX_YAW] + arm_ft[0] * fy - arm_ft[1] * fx) * nm_per_ftlbf
        if col < n_surfaces:
            b_nm[AX_ROLL, col] = mx
            b_nm[AX_PITCH, col] = my
            b_nm[AX_YAW, col] = mz
        else:
            moment_nm[AX_ROLL] = mx
            moment_nm[AX_PITCH] = my
            moment_nm[AX_YAW] = mz


@njit(**_JIT)
def evaluate(op, const, arg, kid_start, kid_count, kids, row_start, n_rows, col_start, n_cols,
             data_start, keys, table_data, term_root, term_axis,
             qbar_pa, mach, alpha_rad, beta_rad, positions_rad, arm_ft, psf_per_pa,
             nm_per_ftlbf, inputs, val, grad, sums, sums_grad, moment_nm, b_nm):
    """``evaluate_inline`` called from Python (``ControlEffectiveness.at``)."""
    evaluate_inline(op, const, arg, kid_start, kid_count, kids, row_start, n_rows, col_start,
                    n_cols, data_start, keys, table_data, term_root, term_axis, qbar_pa, mach,
                    alpha_rad, beta_rad, positions_rad, arm_ft, psf_per_pa, nm_per_ftlbf,
                    inputs, val, grad, sums, sums_grad, moment_nm, b_nm)


@njit(**_JIT, inline="always")
def evaluate_inline(op, const, arg, kid_start, kid_count, kids, row_start, n_rows, col_start,
                    n_cols, data_start, keys, table_data, term_root, term_axis,
                    qbar_pa, mach, alpha_rad, beta_rad, positions_rad, arm_ft, psf_per_pa,
                    nm_per_ftlbf, inputs, val, grad, sums, sums_grad, moment_nm, b_nm):
    """The surface terms' moments about the CG (``moment_nm``, 3) and their derivatives over
    the surfaces' positions (``b_nm``, 3 x n) at one flight condition.

    The first fifteen arguments are the fields of ``Program`` in its order (``*program``):
    passed one by one, since numba unboxes a tuple of arrays from Python about ten times
    slower than the arrays themselves. Then the flight condition (Pa, -, rad, rad), the
    positions (rad, n), the aerodynamic reference point from the CG (ft, body axes) and the
    unit factors (arguments, not module globals, which numba would freeze into its disk
    cache). ``inputs`` (N_FLIGHT_INPUTS + n), ``val`` (nodes), ``grad`` (nodes x n), ``sums``
    (9) and ``sums_grad`` (9 x n) are work arrays."""
    n_surfaces = positions_rad.shape[0]
    inputs[IN_QBAR_PSF] = qbar_pa * psf_per_pa
    inputs[IN_MACH] = mach
    inputs[IN_ALPHA_RAD] = alpha_rad
    inputs[IN_BETA_RAD] = beta_rad
    for j in range(n_surfaces):
        inputs[N_FLIGHT_INPUTS + j] = positions_rad[j]
    run_nodes(op, const, arg, kid_start, kid_count, kids, row_start, n_rows, col_start,
               n_cols, data_start, keys, table_data, inputs, n_surfaces, val, grad)
    _sum_about_cg(term_root, term_axis, val, grad, n_surfaces, alpha_rad, beta_rad, arm_ft,
                  nm_per_ftlbf, sums, sums_grad, moment_nm, b_nm)


# --- parsing the XML into the program -----------------------------------------------------

@dataclass(eq=False)
class _Node:
    op: int
    const: float = 0.0
    arg: int = -1
    kids: tuple[_Node, ...] = ()
    table: tuple[np.ndarray, np.ndarray | None, np.ndarray] | None = None
    surfaces: frozenset[int] = frozenset()  # the surface positions it depends on
    unknown: frozenset[str] = frozenset()  # what it uses that the onboard model lacks


def _make(op: int, kids: tuple[_Node, ...] = (), **kw) -> _Node:
    return _Node(op, kids=kids, surfaces=frozenset().union(*(k.surfaces for k in kids)),
                 unknown=frozenset().union(*(k.unknown for k in kids)), **kw)


def _const(x: float) -> _Node:
    return _Node(OP_CONST, const=float(x))


def _number(elem: ET.Element | None, per_unit: Mapping[str, float], default_unit: str,
            what: str) -> float:
    if elem is None or elem.text is None:
        raise EffectivenessError(f"{what}: missing")
    unit = (elem.get("unit") or default_unit).upper()
    if unit not in per_unit:
        raise EffectivenessError(f"{what}: unit {unit!r} not known (one of "
                                 f"{', '.join(per_unit)})")
    return float(elem.text) * per_unit[unit]


def location_in(elem: ET.Element, what: str) -> np.ndarray:
    """A JSBSim ``<location>`` (x, y, z; ``unit`` IN by default, or FT, M, CM, MM) in inches,
    structural frame (x aft, y right, z up).

    Raises
    ------
    EffectivenessError
        The unit is not known (``what`` names the element)."""
    unit = (elem.get("unit") or "IN").upper()
    if unit not in _FT_PER:
        raise EffectivenessError(f"{what}: unit {unit!r} not known")
    scale = _FT_PER[unit] * 12.0
    return np.array([float(elem.findtext(a, "0")) * scale for a in ("x", "y", "z")])


def _metrics(root: ET.Element, xml: Path) -> dict[str, float]:
    m = root.find("metrics")
    if m is None:
        raise EffectivenessError(f"{xml}: no <metrics>")
    sw = _number(m.find("wingarea"), _FT2_PER, "FT2", f"{xml}: metrics/wingarea")
    bw = _number(m.find("wingspan"), _FT_PER, "FT", f"{xml}: metrics/wingspan")
    cbar = _number(m.find("chord"), _FT_PER, "FT", f"{xml}: metrics/chord")

    def opt(tag: str, per: Mapping[str, float], unit: str) -> float:
        e = m.find(tag)
        return 0.0 if e is None else _number(e, per, unit, f"{xml}: metrics/{tag}")

    sh, lh = opt("htailarea", _FT2_PER, "FT2"), opt("htailarm", _FT_PER, "FT")
    sv, lv = opt("vtailarea", _FT2_PER, "FT2"), opt("vtailarm", _FT_PER, "FT")
    iw_deg = float(m.findtext("wing_incidence", "0"))
    return {"metrics/Sw-sqft": sw, "metrics/bw-ft": bw, "metrics/cbarw-ft": cbar,
            "metrics/Sh-sqft": sh, "metrics/lh-ft": lh, "metrics/Sv-sqft": sv,
            "metrics/lv-ft": lv, "metrics/iw-deg": iw_deg, "metrics/iw-rad": iw_deg / RAD_TO_DEG,
            "metrics/lh-norm": lh / cbar, "metrics/lv-norm": lv / bw,
            "metrics/vbarh-norm": sh * lh / (sw * cbar), "metrics/vbarv-norm": sv * lv / (sw * bw)}


def design_masses(root: ET.Element, xml: Path) -> list[tuple[float, np.ndarray]]:
    """What makes the design CG: (weight in lb, ``location_in`` in inches, structural frame)
    of the empty aircraft at its ``<mass_balance>`` CG, then of each point mass and of each
    tank's initial contents, in the XML's order.

    Raises
    ------
    EffectivenessError
        No ``<location name="CG">`` in ``<mass_balance>``, or a weight or location is missing
        or in an unknown unit."""
    mb = root.find("mass_balance")
    cg_elem = None if mb is None else mb.find("location[@name='CG']")
    if cg_elem is None:
        raise EffectivenessError(f"{xml}: no <location name=\"CG\"> in <mass_balance>")
    masses = [(_number(mb.find("emptywt"), _LB_PER, "LBS", f"{xml}: emptywt"),
               location_in(cg_elem, f"{xml}: CG"))]
    for pm in mb.findall("pointmass"):
        masses.append((_number(pm.find("weight"), _LB_PER, "LBS", f"{xml}: pointmass"),
                       location_in(pm.find("location"), f"{xml}: pointmass")))
    for tank in root.findall("propulsion/tank"):
        if tank.find("contents") is not None and tank.find("location") is not None:
            masses.append((_number(tank.find("contents"), _LB_PER, "LBS", f"{xml}: tank"),
                           location_in(tank.find("location"), f"{xml}: tank")))
    return masses


def design_cg_in(root: ET.Element, xml: Path) -> np.ndarray:
    """The design CG (inches, structural frame): ``design_masses`` weighted."""
    masses = design_masses(root, xml)
    return sum(w * r for w, r in masses) / sum(w for w, _ in masses)


def design_arm_ft(root: ET.Element, xml: Path) -> np.ndarray:
    """The aerodynamic reference point relative to the design CG, in body axes (ft): the CG of
    the empty weight, the tanks' initial contents and the point masses the XML declares."""
    where = {e.get("name"): e for e in root.findall("metrics/location")}
    if "AERORP" not in where:
        raise EffectivenessError(f"{xml}: no <location name=\"AERORP\"> in <metrics>")
    rp = location_in(where["AERORP"], f"{xml}: AERORP")
    d = (rp - design_cg_in(root, xml)) / 12.0
    # structural (x aft, y right, z up) to body (x forward, y right, z down)
    return np.array([-d[0], d[1], -d[2]])


@dataclass
class _Parser:
    xml: Path
    root: ET.Element
    surfaces: tuple[str, ...]
    position_props: dict[str, int]
    effectiveness_props: set[str]
    metrics: dict[str, float]
    functions: dict[str, ET.Element] = field(default_factory=dict)
    gains: dict[str, ET.Element] = field(default_factory=dict)
    _memo: dict[str, _Node] = field(default_factory=dict)
    _busy: set[str] = field(default_factory=set)
    _inputs: dict[int, _Node] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.functions = {f.get("name"): f for f in self.root.iter("function")
                          if f.get("name")}
        for comp in self.root.iter("pure_gain"):
            name = comp.get("name", "")
            self.gains[name if "/" in name else f"fcs/{name}"] = comp

    def _input(self, slot: int) -> _Node:
        if slot not in self._inputs:
            dep = frozenset({slot - N_FLIGHT_INPUTS}) if slot >= N_FLIGHT_INPUTS else frozenset()
            self._inputs[slot] = _Node(OP_INPUT, arg=slot, surfaces=dep)
        return self._inputs[slot]

    def _flight(self, name: str) -> _Node | None:
        base = {"aero/qbar-psf": (IN_QBAR_PSF, 1.0, False),
                "velocities/mach": (IN_MACH, 1.0, False),
                "aero/alpha-rad": (IN_ALPHA_RAD, 1.0, False),
                "aero/alpha-deg": (IN_ALPHA_RAD, RAD_TO_DEG, False),
                "aero/beta-rad": (IN_BETA_RAD, 1.0, False),
                "aero/beta-deg": (IN_BETA_RAD, RAD_TO_DEG, False),
                "aero/mag-beta-rad": (IN_BETA_RAD, 1.0, True),
                "aero/mag-beta-deg": (IN_BETA_RAD, RAD_TO_DEG, True)}.get(name)
        if base is None:
            return None
        slot, scale, magnitude = base
        node = self._input(slot)
        if magnitude:
            node = _make(OP_ABS, (node,))
        return node if scale == 1.0 else _make(OP_PRODUCT, (_const(scale), node))

    def prop(self, text: str) -> _Node:
        name = text.strip()
        if name.startswith("-"):
            return _make(OP_PRODUCT, (_const(-1.0), self.prop(name[1:])))
        node = self._flight(name)
        if node is not None:
            return node
        if name in self.metrics:
            return _const(self.metrics[name])
        if name in self.position_props:
            return self._input(N_FLIGHT_INPUTS + self.position_props[name])
        if name in self.effectiveness_props:
            return _const(1.0)  # the design surface: a diagnosed loss scales B outside
        if name in self.functions or name in self.gains:
            if name in self._memo:
                return self._memo[name]
            if name in self._busy:
                raise EffectivenessError(f"{self.xml}: {name} is defined through itself")
            self._busy.add(name)
            try:
                node = (self.function(self.functions[name]) if name in self.functions
                        else self._gain(self.gains[name], name))
            finally:
                self._busy.discard(name)
            self._memo[name] = node
            return node
        return _Node(OP_CONST, const=math.nan, unknown=frozenset({name}))

    def _gain(self, comp: ET.Element, name: str) -> _Node:
        inputs = comp.findall("input")
        gain = comp.findtext("gain", "1")
        try:
            k = float(gain)
        except ValueError:
            k = None
        if len(inputs) != 1 or k is None or comp.find("clipto") is not None:
            return _Node(OP_CONST, const=math.nan,
                         unknown=frozenset({f"{name} (a pure_gain with a property gain, "
                                            "a clip or several inputs)"}))
        return _make(OP_PRODUCT, (_const(k), self.prop(inputs[0].text or "")))

    def function(self, elem: ET.Element) -> _Node:
        body = [c for c in elem if c.tag != "description"]
        if len(body) != 1:
            return _Node(OP_CONST, const=math.nan, unknown=frozenset(
                {f"function {elem.get('name')!r} with {len(body)} operations"}))
        return self.expr(body[0])

    def expr(self, e: ET.Element) -> _Node:
        tag = e.tag
        kids = [c for c in e if c.tag != "description"]
        if tag in ("value", "v"):
            try:
                return _const(float(e.text))
            except (TypeError, ValueError):
                raise EffectivenessError(f"{self.xml}: <{tag}> {e.text!r} is not a number"
                                         ) from None
        if tag in ("property", "p"):
            return self.prop(e.text or "")
        if tag in ("table", "t"):
            return self.table(e)
        if tag in _NARY and kids:
            return _make(_NARY[tag], tuple(self.expr(c) for c in kids))
        if tag in _BINARY and len(kids) == 2:
            return _make(_BINARY[tag], tuple(self.expr(c) for c in kids))
        if tag in _UNARY and len(kids) == 1:
            return _make(_UNARY[tag], (self.expr(kids[0]),))
        # not evaluable: still say which surfaces it would depend on
        seen = [self.prop(p.text or "") for p in e.iter() if p.tag in
                ("property", "p", "independentVar")]
        return _Node(OP_CONST, const=math.nan,
                     surfaces=frozenset().union(*(s.surfaces for s in seen)),
                     unknown=frozenset({f"<{tag}> with {len(kids)} arguments"}))

    def table(self, e: ET.Element) -> _Node:
        ivars = e.findall("independentVar")
        datas = e.findall("tableData")
        if e.get("name") and not ivars:  # a reference to a table defined elsewhere
            return self.prop(e.get("name"))
        order = {"row": 0, "column": 1}
        ivars = sorted(ivars, key=lambda v: order.get(v.get("lookup", "row"), 2))
        args = tuple(self.prop(v.text or "") for v in ivars)
        if len(datas) != 1 or len(ivars) not in (1, 2) or any(
                v.get("lookup", "row") not in order for v in ivars):
            return _Node(OP_CONST, const=math.nan,
                         surfaces=frozenset().union(*(a.surfaces for a in args)),
                         unknown=frozenset({f"a <table> of {len(ivars)} variables"}))
        lines = [ln.split() for ln in (datas[0].text or "").strip().splitlines() if ln.strip()]
        try:
            if len(ivars) == 1:
                rows = np.array([float(ln[0]) for ln in lines])
                data = np.array([float(ln[1]) for ln in lines])
                if any(len(ln) != 2 for ln in lines):
                    raise ValueError
                cols = None
            else:
                cols = np.array([float(x) for x in lines[0]])
                rows = np.array([float(ln[0]) for ln in lines[1:]])
                data = np.array([[float(x) for x in ln[1:]] for ln in lines[1:]])
                if data.shape != (len(rows), len(cols)):
                    raise ValueError
        except (ValueError, IndexError):
            raise EffectivenessError(f"{self.xml}: a <table> over "
                                     f"{[v.text for v in ivars]} is malformed") from None
        for keys in (rows, cols):
            if keys is not None and (len(keys) == 0 or np.any(np.diff(keys) <= 0)):
                raise EffectivenessError(f"{self.xml}: a <table> over "
                                         f"{[v.text for v in ivars]} needs increasing "
                                         "breakpoints")
        return _make(OP_TABLE, args, table=(rows, cols, data.ravel()))


def _flatten(terms: list[tuple[_Node, int]], n_surfaces: int) -> Program:
    nodes: list[_Node] = []
    index: dict[int, int] = {}

    def visit(node: _Node) -> int:
        key = id(node)
        if key not in index:
            for kid in node.kids:
                visit(kid)
            index[key] = len(nodes)
            nodes.append(node)
        return index[key]

    roots = [visit(node) for node, _ in terms]
    kids, kid_start, kid_count = [], [], []
    row_start, n_rows, col_start, n_cols, data_start = [], [], [], [], []
    keys: list[float] = []
    data: list[float] = []
    args = []
    for node in nodes:
        kid_start.append(len(kids))
        kid_count.append(len(node.kids))
        kids += [index[id(k)] for k in node.kids]
        arg = node.arg
        if node.op == OP_TABLE:
            rows, cols, values = node.table
            arg = len(row_start)
            row_start.append(len(keys))
            n_rows.append(len(rows))
            keys += rows.tolist()
            col_start.append(len(keys))
            n_cols.append(0 if cols is None else len(cols))
            keys += [] if cols is None else cols.tolist()
            data_start.append(len(data))
            data += values.tolist()
        args.append(arg)

    def ints(x) -> np.ndarray:
        return np.asarray(x, dtype=np.int64)

    def floats(x) -> np.ndarray:
        return np.asarray(x, dtype=np.float64)

    return Program(
        op=ints([n.op for n in nodes]), const=floats([n.const for n in nodes]),
        arg=ints(args), kid_start=ints(kid_start), kid_count=ints(kid_count), kids=ints(kids),
        row_start=ints(row_start), n_rows=ints(n_rows), col_start=ints(col_start),
        n_cols=ints(n_cols), data_start=ints(data_start), keys=floats(keys),
        table_data=floats(data), term_root=ints(roots),
        term_axis=ints([axis for _, axis in terms]))


def _read_aircraft(aircraft_dir: str | Path):
    """The manifest, the XML's path and its parsed root of ``aircraft_dir``."""
    aircraft_dir = Path(aircraft_dir)
    manifest = read_manifest(aircraft_dir)
    xml = aircraft_dir / f"{aircraft_dir.name}.xml"
    try:
        root = ET.parse(xml).getroot()
    except (OSError, ET.ParseError) as exc:
        raise AircraftError(f"{xml}: {exc}") from exc
    return manifest, xml, root


@dataclass(frozen=True, eq=False)  # it holds arrays: no elementwise ==
class MomentTerms:
    """Every ``<function>`` of the XML's ROLL, PITCH and YAW axes, whichever surfaces it
    depends on (none, for static stability and damping), as one ``Program`` over what the
    flight computer knows (``moment_terms``).

    Term t (``program.term_root[t]``, ``program.term_axis[t]`` in AX_ROLL .. AX_YAW) is the
    function ``names[t]`` of that axis, in ft lbf about the aerodynamic reference point;
    ``depends_on[t]`` are the input slots after the flight inputs it depends on (surface j is
    slot j; ``extra_inputs[e]`` is slot n + e) and ``unknown[t]`` what it uses that the
    interpreter does not evaluate (a term with any is NaN: refuse the aircraft). Inputs:
    ``inputs[:N_FLIGHT_INPUTS]`` (IN_QBAR_PSF .. IN_BETA_RAD), then ``n_slots`` slots
    (surface positions in rad, then the extra inputs in their properties' own units);
    ``run_nodes(*program[:13], inputs, n_slots, val, grad)`` evaluates every node and its
    gradient over those slots. ``metrics`` are the XML's ``<metrics>`` (``metrics/...``
    names, feet); ``root`` and ``xml`` the parsed file."""

    xml: Path
    root: ET.Element
    surfaces: tuple[str, ...]
    extra_inputs: tuple[str, ...]
    program: Program
    names: tuple[str, ...]
    depends_on: tuple[frozenset[int], ...]
    unknown: tuple[frozenset[str], ...]
    metrics: dict[str, float]

    @property
    def n_slots(self) -> int:
        """Input slots after the flight inputs: the surfaces', then ``extra_inputs``."""
        return len(self.surfaces) + len(self.extra_inputs)


def moment_terms(aircraft_dir: str | Path, extra_inputs: tuple[str, ...] = ()) -> MomentTerms:
    """The moment axes' terms of ``aircraft_dir``'s XML, each surface with effectiveness 1 (the
    design surface), as the interpreter evaluates them: q-bar, Mach, alpha, beta, the
    metrics, the surfaces' positions, the XML's named functions and pure gains, and the
    properties ``extra_inputs`` (e.g. ``velocities/p-rad_sec``, ``aero/bi2vel``), each given
    an input slot after the surfaces'. The force axes are not included: the moments are about
    the aerodynamic reference point (``design_arm_ft`` says how far that is from the CG).

    Raises
    ------
    AircraftError
        The manifest is malformed, or the XML missing or unreadable.
    EffectivenessError
        No ``<aerodynamics>`` or ``<metrics>``, or a malformed number or table in a term. A
        term that uses what the interpreter does not know is not an error here: its
        ``unknown`` names it.
    """
    manifest, xml, root = _read_aircraft(aircraft_dir)
    surfaces = manifest.surfaces
    n = len(surfaces)
    extra = tuple(extra_inputs)
    slots = {manifest.prop("position_rad", s): j for j, s in enumerate(surfaces)}
    slots.update({p: n + j for j, p in enumerate(extra)})
    metrics = _metrics(root, xml)
    parser = _Parser(xml, root, surfaces, slots, set(manifest.props("effectiveness")), metrics)
    aero = root.find("aerodynamics")
    if aero is None:
        raise EffectivenessError(f"{xml}: no <aerodynamics>")
    terms: list[tuple[_Node, int]] = []
    names: list[str] = []
    for axis in aero.findall("axis"):
        axis_name = (axis.get("name") or "").upper()
        if axis_name not in MOMENT_AXES:
            continue
        for f in axis.findall("function"):
            terms.append((parser.function(f), MOMENT_AXES[axis_name]))
            names.append(f.get("name", "(unnamed)"))
    return MomentTerms(xml, root, surfaces, extra, _flatten(terms, n + len(extra)),
                       tuple(names), tuple(node.surfaces for node, _ in terms),
                       tuple(node.unknown for node, _ in terms), metrics)


# the axis of a moment, as the rows of B
ROWS = ("roll", "pitch", "yaw")

# An entry of B below this fraction of its row's largest, or a singular value of the
# row-scaled B below this fraction of its largest, counts as zero: an exact zero is what an
# absent term gives, and round-off in the evaluated terms is 1e-16 relative.
CONTROLLABILITY_RTOL = 1e-9


@dataclass(frozen=True, eq=False)  # it holds an array: no elementwise ==
class Controllability:
    """Which surfaces move which axis at one flight condition, and the rank of B there.

    ``movers[axis]`` (``axis`` in ``ROWS``) are the surfaces whose column has a non-zero entry
    on that axis; ``rank`` is the rank of B with each row scaled to its largest entry (the
    rows' units differ by the reference lengths, and scaling rows changes no rank). When the
    rank is short of 3 with every axis moved, ``locked_direction`` is the unit moment
    direction (roll, pitch, yaw; rows scaled) no combination of surfaces makes, else None.
    ``b_nm_per_rad`` is B there (3 x n); ``source`` the aircraft XML."""

    source: str
    surfaces: tuple[str, ...]
    b_nm_per_rad: np.ndarray
    movers: dict[str, tuple[str, ...]]
    rank: int
    locked_direction: tuple[float, float, float] | None

    @property
    def unmoved_axes(self) -> tuple[str, ...]:
        return tuple(a for a in ROWS if not self.movers[a])

    @property
    def controllable(self) -> bool:
        """Every axis moved and the three independently (rank 3)."""
        return self.rank == len(ROWS)

    def problem(self) -> str | None:
        """What makes B singular, in one sentence naming the XML and the axes; None when the
        aircraft is controllable on all three axes."""
        if self.controllable:
            return None
        if self.unmoved_axes:
            return (f"{self.source}: no surface moves the {' and '.join(self.unmoved_axes)} "
                    f"axis (B has rank {self.rank}; surfaces: {', '.join(self.surfaces)}): "
                    "the allocator cannot control it")
        d = self.locked_direction
        return (f"{self.source}: the surfaces move roll, pitch and yaw only in fixed "
                f"proportions (B has rank {self.rank}); no deflection makes the moment "
                f"direction roll {d[0]:+.3f}, pitch {d[1]:+.3f}, yaw {d[2]:+.3f} (rows scaled "
                "to their largest entry)")

    def check(self) -> None:
        """Raise ``EffectivenessError`` with ``problem()`` when B is singular on an axis."""
        message = self.problem()
        if message is not None:
            raise EffectivenessError(message)


def controllability_of(b_nm_per_rad: np.ndarray, surfaces: tuple[str, ...], source: str = "",
                       rtol: float = CONTROLLABILITY_RTOL) -> Controllability:
    """``Controllability`` of a given B (3 x n, rows ``ROWS``), e.g. one whose columns the
    diagnosis has scaled or removed."""
    b = np.asarray(b_nm_per_rad, dtype=np.float64)
    if b.shape != (len(ROWS), len(surfaces)):
        raise ValueError(f"b_nm_per_rad: shape {b.shape}, expected {(len(ROWS), len(surfaces))}")
    row_max = np.max(np.abs(b), axis=1) if b.size else np.zeros(len(ROWS))
    moved = np.abs(b) > rtol * row_max[:, None]
    moved &= row_max[:, None] > 0.0
    movers = {a: tuple(s for s, m in zip(surfaces, moved[i]) if m) for i, a in enumerate(ROWS)}
    scaled = np.where(moved, b, 0.0) / np.where(row_max > 0.0, row_max, 1.0)[:, None]
    if scaled.size:
        u, sv, _ = np.linalg.svd(scaled)
        rank = int(np.sum(sv > rtol * sv[0])) if sv.size and sv[0] > 0.0 else 0
    else:
        rank = 0
    locked = None
    if rank < len(ROWS) and all(movers.values()):
        locked = tuple(float(x) for x in u[:, -1])
    return Controllability(str(source), tuple(surfaces), b.copy(), movers, rank, locked)


class ControlEffectiveness:
    """Each surface's roll, pitch and yaw moment per radian (N m/rad) from the aircraft's
    design aerodynamics, at a flight condition.

    Build it once per aircraft (``from_aircraft``); call ``at`` each step or at a scheduled
    rate. ``terms`` names the XML functions evaluated, by surface:
    ``{surface: ((function name, axis name), ...)}``; ``source`` is the XML they came from.
    """

    def __init__(self, surfaces: tuple[str, ...], program: Program, arm_ft: np.ndarray,
                 terms: Mapping[str, tuple[tuple[str, str], ...]], source: str | Path = ""):
        self.surfaces = tuple(surfaces)
        self.program = program
        self.arm_ft = np.ascontiguousarray(arm_ft, dtype=np.float64)
        self.terms = dict(terms)
        self.source = str(source)
        n = len(self.surfaces)
        self._zero_positions = np.zeros(n)
        self._moment = np.zeros(3)
        self._b = np.zeros((3, n))
        # the work arrays, after the program: what evaluate() takes besides the condition
        self._work = (np.zeros(N_FLIGHT_INPUTS + n), np.zeros(len(program.op)),
                      np.zeros((len(program.op), n)), np.zeros(N_AXES_OUT),
                      np.zeros((N_AXES_OUT, n)))

    @classmethod
    def from_aircraft(cls, aircraft_dir: str | Path) -> ControlEffectiveness:
        """Parse the surface terms of ``aircraft_dir``'s XML.

        Raises
        ------
        AircraftError
            The manifest is malformed or the XML missing.
        EffectivenessError
            A surface term uses what the onboard model cannot evaluate (named). A surface
            that no term depends on is not an error here: its column of B is zero, and
            ``terms`` shows it with no functions.
        """
        manifest, xml, root = _read_aircraft(aircraft_dir)
        surfaces = manifest.surfaces
        parser = _Parser(xml, root, surfaces,
                         {manifest.prop("position_rad", s): j for j, s in enumerate(surfaces)},
                         set(manifest.props("effectiveness")), _metrics(root, xml))
        aero = root.find("aerodynamics")
        if aero is None:
            raise EffectivenessError(f"{xml}: no <aerodynamics>")
        if aero.find("aero_ref_pt_shift_x") is not None:
            raise EffectivenessError(f"{xml}: <aero_ref_pt_shift_x> is not supported by the "
                                     "onboard model")
        arm = design_arm_ft(root, xml)
        with_forces = bool(np.any(np.abs(arm) > 1e-9))
        terms: list[tuple[_Node, int]] = []
        named: dict[str, list[tuple[str, str]]] = {s: [] for s in surfaces}
        problems: list[str] = []
        axis_names = {(a.get("name") or "").upper() for a in aero.findall("axis")}
        # JSBSim reads SIDE in body axes beside AXIAL and NORMAL, in wind axes beside LIFT
        # and DRAG
        body_side = bool(axis_names & {"AXIAL", "NORMAL"})
        for axis in aero.findall("axis"):
            axis_name = (axis.get("name") or "").upper()
            if axis_name in MOMENT_AXES:
                out, sign = MOMENT_AXES[axis_name], 1.0
            elif axis_name in FORCE_AXES:
                if not with_forces:
                    continue
                out, sign = (AX_Y, 1.0) if axis_name == "SIDE" and body_side else \
                    FORCE_AXES[axis_name]
            else:
                problems.append(f"{xml}: <axis name={axis.get('name')!r}> is not an axis the "
                                f"onboard model knows ({', '.join([*MOMENT_AXES, *FORCE_AXES])})")
                continue
            for f in axis.findall("function"):
                node = parser.function(f)
                if not node.surfaces:
                    continue
                fname = f.get("name", "(unnamed)")
                if node.unknown:
                    problems.append(
                        f"{xml}: {fname} ({axis_name}) depends on "
                        f"{', '.join(surfaces[j] for j in sorted(node.surfaces))} and on "
                        f"{', '.join(sorted(node.unknown))}, which the onboard model does not "
                        "evaluate (it knows q-bar, Mach, alpha, beta, the metrics, the surfaces' "
                        "positions and effectiveness, the XML's named functions and pure gains; "
                        f"elements: {', '.join(SUPPORTED_ELEMENTS)})")
                    continue
                if sign != 1.0:
                    node = _make(OP_PRODUCT, (_const(sign), node))
                terms.append((node, out))
                for j in node.surfaces:
                    named[surfaces[j]].append((fname, axis_name))
        if problems:
            raise EffectivenessError("\n".join(problems))
        program = _flatten(terms, len(surfaces))
        return cls(surfaces, program, arm, {s: tuple(v) for s, v in named.items()}, xml)

    def _run(self, qbar_pa: float, mach: float, alpha_rad: float, beta_rad: float,
             positions_rad, b_nm: np.ndarray) -> None:
        if positions_rad is None:
            positions_rad = self._zero_positions
        elif not (isinstance(positions_rad, np.ndarray) and positions_rad.dtype == np.float64
                  and positions_rad.shape == self._zero_positions.shape):
            positions_rad = np.ascontiguousarray(positions_rad, dtype=np.float64)
            if positions_rad.shape != self._zero_positions.shape:
                raise ValueError(f"positions_rad: {len(self.surfaces)} values, one per "
                                 f"surface of {self.surfaces} (got shape "
                                 f"{positions_rad.shape})")
        evaluate(*self.program, float(qbar_pa), float(mach), float(alpha_rad),
                 float(beta_rad), positions_rad, self.arm_ft, _PSF_PER_PA, FTLBF_TO_NM,
                 *self._work, self._moment, b_nm)

    def at(self, qbar_pa: float, mach: float, alpha_rad: float = 0.0, beta_rad: float = 0.0,
           positions_rad=None, out: np.ndarray | None = None) -> np.ndarray:
        """B (3 x n, rows roll, pitch, yaw; N m/rad) at dynamic pressure ``qbar_pa`` (Pa),
        Mach ``mach``, ``alpha_rad``, ``beta_rad`` and the surfaces at ``positions_rad``
        (rad, default zero; it matters only where a surface's effect is not linear in its
        deflection). Body axes: positive roll right wing down, pitch nose up, yaw nose right.

        ``out`` (a float64, C-contiguous 3 x n array) receives B and is returned, with no
        allocation: the per-step call. Without it, a new array. ``positions_rad`` is fastest
        as a float64 array of n."""
        if out is None:
            self._run(qbar_pa, mach, alpha_rad, beta_rad, positions_rad, self._b)
            return self._b.copy()
        if out.shape != self._b.shape or out.dtype != np.float64 or not out.flags.c_contiguous:
            raise ValueError(f"out: a C-contiguous float64 array of shape {self._b.shape} "
                             f"(got {out.dtype} {out.shape})")
        self._run(qbar_pa, mach, alpha_rad, beta_rad, positions_rad, out)
        return out

    def controllability(self, qbar_pa: float, mach: float, alpha_rad: float = 0.0,
                        beta_rad: float = 0.0, positions_rad=None) -> Controllability:
        """Which surfaces move which axis, and the rank of B, at the same arguments as
        ``at`` (the trim, for ``check-aircraft``); ``.check()`` raises
        ``EffectivenessError`` naming the XML and the axis when B is singular on an axis."""
        b = self.at(qbar_pa, mach, alpha_rad, beta_rad, positions_rad)
        return controllability_of(b, self.surfaces, self.source)

    def moments_nm(self, qbar_pa: float, mach: float, alpha_rad: float = 0.0,
                   beta_rad: float = 0.0, positions_rad=None) -> np.ndarray:
        """The summed moments (N m, roll, pitch, yaw) of the terms B differentiates, at the
        same arguments as ``at``. Where a term holds more than the surface's own effect (a
        table over alpha and deflection), its whole value is in it: the surfaces' share is
        the difference from the same call at other positions."""
        self._run(qbar_pa, mach, alpha_rad, beta_rad, positions_rad, self._b)
        return self._moment.copy()
