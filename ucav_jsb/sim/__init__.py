"""The truth side and the lockstep: airframe (the JSBSim boundary), actuators, sensors, the
plant's departures, the flight computer's command path and the loop that steps them.

The lockstep's step kernel compiles the actuators' and the sensors' kernels into itself, and
the flight computer's compiles the control side's: numba's cache, keyed on each kernel's own
file, would go on running a callee's old code after an edit. So at import the sources of this
package and of ``ucav_jsb.control`` are compared with those the cache was built from, and a
stale cache is dropped (``ucav_jsb.detector.jitcache``)."""

from pathlib import Path

from ucav_jsb.detector.jitcache import drop_stale_cache

_HERE = Path(__file__).resolve().parent
drop_stale_cache(_HERE, (_HERE.parent / "control",))
