"""The actuator fault kinds, named and numbered the same way on the truth side (the scenario's
``damage`` list), in the detector's output and in the time history's ``<s>_fault_kind`` columns.

The code of a kind is its index here; 0 is a healthy surface. The order is part of the file
format (recorded columns hold the codes): append new kinds, never reorder.
"""

FAULT_KINDS: tuple[str, ...] = (
    "none",         # healthy
    "loss",         # part of the surface shot away: effectiveness and hinge moment x (1 - f)
    "stuck",        # jammed where it is (or at a stated position)
    "hardover",     # runaway to a travel stop at the motor's full rate
    "floating",     # disconnected from its actuator: trails under its own hinge moment
    "oscillatory",  # an oscillation in position and current that is not in the command
    "motor",        # winding fault: torque constant scaled, more current for the same load
)
FAULT_CODE: dict[str, int] = {k: i for i, k in enumerate(FAULT_KINDS)}

# The detector may also report a class that is no single fault: a surface whose current
# carries no hinge load at all, which a floating surface and a loss of the whole surface
# leave alike (the potentiometer on the gear output follows the command either way). To the
# allocator both mean the same: the surface has no authority left and leaves the allocation.
# Its code follows the fault kinds'; it is never a truth kind.
NO_AUTHORITY = "no_authority"
NO_AUTHORITY_CANDIDATES: tuple[str, ...] = ("floating", "loss")
DIAGNOSIS_KINDS: tuple[str, ...] = (*FAULT_KINDS, NO_AUTHORITY)
DIAGNOSIS_CODE: dict[str, int] = {k: i for i, k in enumerate(DIAGNOSIS_KINDS)}
