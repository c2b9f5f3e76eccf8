"""`method: fused`: the current-based and the motion-based estimate together, per surface.

The robust method reads each surface's load in its servo's current; the motion method reads
its moment in the aircraft's motion. Each already says, per surface and per sample, whether
its estimate means anything: the robust method's ``observable`` (hinge load above
``min_current_a``, not gated, calibrated) and the 3 sigma of its estimate's measured noise
(``noise_3sigma``), which resolves a grade step while it is at most ``robust.resolve_step``;
the motion method's ``observable`` (warmed up and the posterior standard deviation of the
effectiveness, deflection error included, at most ``motion.observable_sd``). The two fail
in different places: the current where the load is small (a rudder in coordinated flight,
low q-bar, a load swinging through zero) and until its calibration is done; the motion where
a surface does not move, or moves only together with another (the ailerons). So both run on
every sample, each unchanged (the robust estimator with its fault isolator, the motion
estimator, each with its own acceptance and grading), and per surface one is the
*authority*:

    current  while the current resolves:   observable_c and 3 sigma_c <= resolve_step,
             and its calibration is not suspect (calibration_suspect)
    motion   else, while the motion is observable:   observable_m
    current  else (neither resolves; what the current says stands, as in method robust)

A suspect calibration is the robust method's own finding (its calibrated slope at
``calibration_bound``, its line off the design model beyond the model's stated uncertainty,
or a step inside the calibration window: a hit before or during it); the motion has no
calibration to absorb such a hit.

The authority's graded outputs are the fused diagnosis; the other method's are not used
(an output equal to what the fused diagnosis already holds on that surface is no change and
is dropped). The kinds the fault isolator names from the current and the tracking (stuck,
hard-over, floating, oscillatory, motor) are taken whatever the authority: the motion names
no kind but loss, so it has nothing to set against them. A surface's graded output switches
method only by a new accepted output of the authority, never by the switch itself.

Why a selection and not a weighted mean. Two independent unbiased estimates of one quantity
are best combined by weights inverse to their variances (the minimum-variance combination;
Maybeck, *Stochastic Models, Estimation, and Control*, vol. 1, 1979, ch. 1), and where one
variance is far below the other the combination is the better estimate alone. Here the two
are graded by different acceptance rules (the robust method's change test and noise-sized
acceptance, about 0.2 s; the paper's two windows on the motion estimate, 0.8 s at least),
and a mean of the two would need the slower rule, so the fused method selects: each method's
own resolution test decides whether its variance is small enough to grade a step, and the
faster one is preferred where both resolve. The tests are the methods' own, unchanged, so
where the motion never resolves the fused diagnosis is exactly the robust method's, and
where the current never does, exactly the motion method's (tests/test_fused.py).

Settings: ``robust`` and ``motion`` as for those methods; the stability rule's (window_s,
max_change, block_samples, grade_step, hysteresis) apply to the motion estimate as in method
motion. The paper method's current settings (filter_hz, filter_order, estimator_tau_s,
min_current_a, model_error) apply to the robust part as in method robust; a probe, if
configured, is the robust part's.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ucav_jsb.faults import FAULT_CODE

from .config import DetectorConfig
from .estimator import N_OUT

CURRENT, MOTION = 0.0, 1.0  # the authority's codes, per surface
_LOSS = FAULT_CODE["loss"]
_NONE = FAULT_CODE["none"]
# rows of each method's output block (``FailureDetector.view`` / ``MotionDetector.view``)
_MODEL, _EST, _GRADE, _OBS, _NOISE = range(N_OUT)


@njit(cache=True, nogil=True, error_model="numpy")
def _arbitrate(c_out, c_suspect, m_out, resolve_step, authority, out):
    """Each surface's authority this sample (CURRENT or MOTION, see the module docstring)
    and the fused running outputs: the authority's estimate and 3 sigma, observable where
    either is, the current side's model current. The graded row is the caller's."""
    for i in range(c_out.shape[1]):
        # NaN (calibrating, unobservable) compares false: the current does not resolve
        current_resolves = (c_out[_OBS, i] > 0.0 and c_out[_NOISE, i] <= resolve_step
                            and c_suspect[i] == 0.0)
        use_motion = not current_resolves and m_out[_OBS, i] > 0.0
        authority[i] = MOTION if use_motion else CURRENT
        src = m_out if use_motion else c_out
        out[_MODEL, i] = c_out[_MODEL, i]
        out[_EST, i] = src[_EST, i]
        out[_NOISE, i] = src[_NOISE, i]
        out[_OBS, i] = 1.0 if (c_out[_OBS, i] > 0.0 or m_out[_OBS, i] > 0.0) else 0.0


class FusedDetector:
    """The robust estimator with its fault isolator (``DiagnosingDetector``) and the motion
    estimator (``MotionDetector``) on the same samples, one diagnosis stream per surface
    from the authority (module docstring). Outputs as ``DiagnosingDetector``'s: (time_s,
    surface index, accepted value, grade, kind code)."""

    def __init__(self, current, motion, resolve_step: float):
        n = len(motion.model.surfaces)
        self.current = current
        self.motion = motion
        self.resolve_step = float(resolve_step)
        self._c_out = current.estimator._out
        # the robust method's own flag of a suspect calibration, where it gives one
        suspect = current.estimator.view.get("calibration_suspect")
        self._c_suspect = np.zeros(n) if suspect is None else suspect
        self._m_out = motion._out
        self._out = np.full((N_OUT, n), np.nan)
        self._out[_GRADE] = 0.0
        self._kinds = np.zeros(n)
        self.authority = np.zeros(n)
        self._diagnoses: list[tuple[float, int, float, float, int]] = []
        self._seen_c = 0
        self._seen_m = 0
        self.view = {"current_model_a": self._out[_MODEL], "failure_est": self._out[_EST],
                     "grade": self._out[_GRADE], "observable": self._out[_OBS],
                     "noise_3sigma": self._out[_NOISE], "fault_kind": self._kinds,
                     "calibration_suspect": self._c_suspect, "authority": self.authority}

    @classmethod
    def build(cls, config: DetectorConfig, onboard_model, motion_model,
              sample_dt_s: float) -> FusedDetector:
        """Both estimators from the scenario's ``detector`` settings (method fused): the
        robust one with its isolator on the onboard hinge and motor model, the motion one
        on the onboard moment model."""
        from .estimator import FailureDetector
        from .isolation import DiagnosingDetector, FaultIsolator
        from .motion import MotionDetector

        if config.method != "fused":
            raise ValueError(f"detector.method: FusedDetector flies method 'fused', not "
                             f"{config.method!r}")
        robust = config.model_copy(update={"method": "robust"})
        current = DiagnosingDetector(FailureDetector(robust, onboard_model, sample_dt_s),
                                     FaultIsolator(robust, onboard_model, sample_dt_s))
        motion = MotionDetector(config.model_copy(update={"method": "motion", "probe": None}),
                                motion_model, sample_dt_s)
        return cls(current, motion, config.robust.resolve_step)

    @property
    def probe_rad(self) -> np.ndarray | None:
        """The robust part's probe offset for the command path (None: it does not probe)."""
        return self.current.probe_rad

    def update(self, current_a: np.ndarray, position_rad: np.ndarray, command_rad: np.ndarray,
               flight_state: np.ndarray, gyro_rad_s: np.ndarray,
               pitot_pa: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Consume one sample (SI): both methods' inputs. Returns views of this sample's
        fused outputs per surface (reused buffers: copy to keep); ``authority`` is CURRENT
        or MOTION per surface."""
        current = self.current
        current.update(current_a, position_rad, command_rad, flight_state, pitot_pa)
        self.motion.update(position_rad, flight_state, gyro_rad_s, pitot_pa)
        _arbitrate(self._c_out, self._c_suspect, self._m_out, self.resolve_step,
                   self.authority, self._out)
        if len(current._diagnoses) != self._seen_c or self.motion._n_events != self._seen_m:
            self._collect()
        return self.view

    def _collect(self) -> None:
        """This sample's new outputs of either method: the authority's, and every kind the
        isolator names, become the fused diagnosis where they change it. Once the isolator
        has named a kind other than loss on a surface, the motion's grades leave it (as the
        current estimator's do, ``DiagnosingDetector``)."""
        new_c = self.current._diagnoses[self._seen_c:]
        new_m = self.motion.outputs[self._seen_m:]
        self._seen_c += len(new_c)
        self._seen_m += len(new_m)
        for t, i, v, g, kind in new_c:
            if math.isnan(v) or self.authority[i] == CURRENT:  # NaN: the isolator's naming
                self._take(t, i, v, g, kind)
        for t, i, v, g in new_m:
            if self.authority[i] == MOTION and self._kinds[i] in (_LOSS, _NONE):
                self._take(t, i, v, g, _LOSS if g > 0.0 else _NONE)

    def _take(self, t: float, i: int, v: float, g: float, kind: int) -> None:
        grade = self._out[_GRADE]
        if grade[i] == g and self._kinds[i] == kind:
            return  # what the diagnosis already holds: no change
        grade[i] = g
        self._kinds[i] = kind
        self._diagnoses.append((t, i, v, g, kind))

    @property
    def calibration_suspect_s(self) -> np.ndarray | None:
        """The robust part's: per surface, when its calibration was found suspect [s]."""
        return getattr(self.current, "calibration_suspect_s", None)

    @property
    def outputs(self) -> list[tuple[float, int, float, float, int]]:
        """Diagnosis changes so far: (time_s, surface index, accepted value, grade, kind)."""
        return list(self._diagnoses)
