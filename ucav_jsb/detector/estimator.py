"""The failure-rate estimator: the paper's method on the rig's samples, streaming and causal.

Per sample and per surface:

1. Onboard model. Dynamic pressure from the detector's own ISA density at the measured altitude
   and the measured true airspeed, or (``qbar_source: pitot``) from the measured static and
   total pressure (``ucav_jsb.detector.airdata``); the healthy hinge moment
   H_model = q S c C_h(delta_meas, alpha_meas or beta_meas) from its own copy of the table
   (bilinear, clamped at the edges as JSBSim's tables are).
2. Ideal standard current from the motor's torque balance, C_m I = J_eq N delta'' + H/N. This
   is the paper's I_s derived from the motor equations (its printed I_s mixes a transfer
   function with time signals); the armature's electrical equation is not needed, because
   torque balance alone relates current to load, whatever the voltage did.
3. The same second-order low-pass (filter_hz, zeta 0.7) on the measured current, on H_model
   and on delta_meas (whose filtered rate, differenced over the step, gives the filtered
   delta''): filtering is linear, so
   filtering both sides identically keeps the ratio exact while removing sensor noise and
   the noise a double derivative would amplify.
4. Remaining effectiveness k from exponentially weighted least squares (memory
   estimator_tau_s). Damage scales the hinge load, not the rotor's inertia, so the measured
   current net of the model's inertial part is regressed on the healthy hinge current I_h:
   k = sum((I_meas - I_inertia) I_h) / sum(I_h^2), f = 1 - k. Near a zero crossing of I_h
   the pointwise ratio is meaningless; the least-squares form weights each sample by I_h^2,
   so those samples count for nothing instead of dividing noise by zero. A surface whose
   weighted hinge-current RMS is below min_current_a carries too little load to tell: it is
   reported unobservable and its estimate is kept out of the stability check (the last
   accepted output holds). "Healthy" and "cannot tell" are different answers.
5. The paper's output check, evaluated every `block_samples` samples from exact per-block
   minima, maxima and sums: accepted when, over two consecutive windows of window_s, the
   estimate ranged no more than max_change within each window and the two window means differ
   by no more than max_change; every sample in both windows must be observable. The accepted
   value (mean of the newer window) is graded to the nearest grade_step; the graded output
   changes only when an accepted value lies more than half a step plus `hysteresis` from the
   current grade (so a value on a half step cannot flicker between neighbours).
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg
from numba import njit

from .config import DetectorConfig
from .airdata import QBAR_SOURCES, onboard_qbar
from .model import OnboardModel

# current_model_a, failure_est, grade, observable, and the robust method's 3 sigma of its
# estimate's noise (NaN from the paper's method, which does not measure it)
N_OUT = 5
# Memory of the load that decides whether a surface needs probing: long against the probe's
# period, so the probe's own zero-mean current does not switch it off.
PROBE_LOAD_TAU_S = 1.0
# Axes about which a left/right pair deflected the same way makes opposite moments (the
# aircraft's convention: positive deflection is trailing edge down on both sides).
MIRRORED_MOMENT_AXES = ("roll",)
INITIAL_OUTPUT_ROWS = 256  # graded-output log; doubled whenever a sample could overflow it

# State row indices (per surface column)
_FI1, _FI2, _FH1, _FH2, _FD1, _FD2, _SXY, _SXX, _SW = range(9)
_BMIN, _BMAX, _BSUM, _BCNT = range(9, 13)
_GRADE, _NBLK, _RING_POS = 13, 14, 15
_PI1, _PH1, _PD1 = 16, 18, 20  # first sections of the 4th-order filters (2 rows each)
_N_STATE = 22


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _bracket(grid, n, x):
    """Index of the interval of grid[:n] holding x and the fraction into it, clamped at the
    ends as JSBSim's tables are."""
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[n - 1]:
        return n - 2, 1.0
    j = 0
    while grid[j + 1] < x:
        j += 1
    return j, (x - grid[j]) / (grid[j + 1] - grid[j])


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _lookup(i, d, f, delta, flow, nd, nf, ch):
    """Bilinear interpolation in surface i's table (nd rows, nf columns)."""
    r0, tr = _bracket(delta[i], nd, d)
    c0, tc = _bracket(flow[i], nf, f)
    t = ch[i]
    a = t[r0, c0] + (t[r0 + 1, c0] - t[r0, c0]) * tr
    b = t[r0, c0 + 1] + (t[r0 + 1, c0 + 1] - t[r0, c0 + 1]) * tr
    return a + (b - a) * tc


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _section(st, r, i, u, ad00, ad01, ad10, ad11, bd0, bd1):
    """One exact-ZOH second-order low-pass section on state rows r, r+1 of column i.
    Returns the new output, the new rate and the rate before the step."""
    x1, x2 = st[r, i], st[r + 1, i]
    y1 = ad00 * x1 + ad01 * x2 + bd0 * u
    y2 = ad10 * x1 + ad11 * x2 + bd1 * u
    st[r, i] = y1
    st[r + 1, i] = y2
    return y1, y2, x2


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _front_end(st, i, sample_index, cur_i, pos_i, qbar, alpha_deg, beta_deg, delta, flow, ch,
               meta, par, order4, pre_row=-1, pre_a=0.0):
    """Steps 1-3 for surface i, shared by every method: the onboard model's healthy hinge
    current and the inertial current, through identical low-passes on the measured current
    (st[_FI1]), the model hinge moment and the deflection (st[_FD1], rate st[_FD2]).
    pre_row >= 0: the three signals first pass an identical first-order low-pass (gain
    pre_a per sample, state rows pre_row .. pre_row + 2). Returns (i_hinge, i_inertia)."""
    ad00, ad01, ad10, ad11, bd0, bd1 = par[0], par[1], par[2], par[3], par[4], par[5]
    sdt = par[15]
    if sample_index == 0:
        # start the filters settled on the first sample, not from zero (a zero start
        # makes a huge, meaningless transient of the ratio)
        st[_FI1, i] = cur_i
        st[_FD1, i] = pos_i
        st[_PI1, i] = cur_i
        st[_PD1, i] = pos_i
    d_deg = pos_i * 57.29577951308232
    flow_deg = beta_deg if meta[2, i] == 1.0 else alpha_deg
    h_model = qbar * meta[3, i] * _lookup(i, d_deg, flow_deg, delta, flow,
                                          int(meta[0, i]), int(meta[1, i]), ch)
    if sample_index == 0:
        st[_FH1, i] = h_model
        st[_PH1, i] = h_model
    cm = meta[4, i]
    gear = meta[5, i]
    jeq = meta[6, i]
    # identical filters on the three signals (exact ZOH of w^2/(s^2 + 2 zeta w s + w^2),
    # once or twice in cascade)
    u_i, u_h, u_d = cur_i, h_model, pos_i
    if pre_row >= 0:
        if sample_index == 0:
            st[pre_row, i] = u_i
            st[pre_row + 1, i] = u_h
            st[pre_row + 2, i] = u_d
        else:
            st[pre_row, i] += pre_a * (u_i - st[pre_row, i])
            st[pre_row + 1, i] += pre_a * (u_h - st[pre_row + 1, i])
            st[pre_row + 2, i] += pre_a * (u_d - st[pre_row + 2, i])
        u_i, u_h, u_d = st[pre_row, i], st[pre_row + 1, i], st[pre_row + 2, i]
    if order4:
        u_i = _section(st, _PI1, i, u_i, ad00, ad01, ad10, ad11, bd0, bd1)[0]
        u_h = _section(st, _PH1, i, u_h, ad00, ad01, ad10, ad11, bd0, bd1)[0]
        u_d = _section(st, _PD1, i, u_d, ad00, ad01, ad10, ad11, bd0, bd1)[0]
    _section(st, _FI1, i, u_i, ad00, ad01, ad10, ad11, bd0, bd1)
    _section(st, _FH1, i, u_h, ad00, ad01, ad10, ad11, bd0, bd1)
    y1, y2, x2 = _section(st, _FD1, i, u_d, ad00, ad01, ad10, ad11, bd0, bd1)
    # filtered delta'': the mean over the step of the filter's second derivative. The
    # state form w^2 (u - y) - 2 zeta w y' would difference the held input against its
    # own lagged filter, which turns the half-sample lag of the hold into a ~12 % error
    # of delta'' at 1 ms and 0.7 Hz (amplified by w^2).
    dd = (y2 - x2) / sdt
    return st[_FH1, i] / (gear * cm), jeq * gear * dd / cm


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _stability_and_grade(st, ring, events, n_events, i, f_est, observable, end_of_block,
                         sample_index, block, nw, max_change, step, hyst, sdt):
    """Step 5 for surface i, on its block rows of ``st`` (_BMIN .. _RING_POS, _GRADE) and its
    ring of block statistics; shared by every method that grades with the paper's rule.
    Appends a graded output to ``events`` when the grade changes; returns the event count."""
    # block accumulators of the estimate (only observable samples count)
    if observable:
        if f_est < st[_BMIN, i]:
            st[_BMIN, i] = f_est
        if f_est > st[_BMAX, i]:
            st[_BMAX, i] = f_est
        st[_BSUM, i] += f_est
        st[_BCNT, i] += 1.0
    if end_of_block:
        p = int(st[_RING_POS, i])
        ring[0, p, i] = st[_BMIN, i]
        ring[1, p, i] = st[_BMAX, i]
        ring[2, p, i] = st[_BSUM, i]
        ring[3, p, i] = st[_BCNT, i]
        st[_RING_POS, i] = (p + 1) % (2 * nw)
        st[_NBLK, i] += 1.0
        st[_BMIN, i] = np.inf
        st[_BMAX, i] = -np.inf
        st[_BSUM, i] = 0.0
        st[_BCNT, i] = 0.0
        if st[_NBLK, i] >= 2 * nw:
            # ring order: oldest block sits at the write position
            start = int(st[_RING_POS, i])
            ok = True
            amin, amax, asum, acnt = np.inf, -np.inf, 0.0, 0.0
            bmin, bmax, bsum, bcnt = np.inf, -np.inf, 0.0, 0.0
            for j in range(2 * nw):
                q = (start + j) % (2 * nw)
                if ring[3, q, i] < block:
                    ok = False
                    break
                if j < nw:
                    amin = min(amin, ring[0, q, i])
                    amax = max(amax, ring[1, q, i])
                    asum += ring[2, q, i]
                    acnt += ring[3, q, i]
                else:
                    bmin = min(bmin, ring[0, q, i])
                    bmax = max(bmax, ring[1, q, i])
                    bsum += ring[2, q, i]
                    bcnt += ring[3, q, i]
            if ok:
                ma = asum / acnt
                mb = bsum / bcnt
                if (amax - amin <= max_change and bmax - bmin <= max_change
                        and abs(mb - ma) <= max_change):
                    g = st[_GRADE, i]
                    if abs(mb - g) > 0.5 * step + hyst:
                        ng = math.floor(mb / step + 0.5) * step
                        if ng < 0.0:
                            ng = 0.0
                        elif ng > 1.0:
                            ng = 1.0
                        if ng != g:  # room guaranteed by the caller (its _make_room)
                            st[_GRADE, i] = ng
                            events[n_events, 0] = sample_index * sdt
                            events[n_events, 1] = i
                            events[n_events, 2] = mb
                            events[n_events, 3] = ng
                            n_events += 1
    return n_events


@njit(cache=True, nogil=True, error_model="numpy")
def _detector_step(st, ring, out, events, n_events, sample_index, cur, pos, fs, air,
                   delta, flow, ch, meta, par):
    """One sample for every surface; arguments are packed because each array argument
    costs ~0.1 us to pass. `par`: ad00 ad01 ad10 ad11 bd0 bd1 w2 2zw (filter), lam,
    min_current, block, n_window_blocks, max_change, step, hysteresis, sample_dt,
    filter_order. `air`: q-bar source (0 ISA, 1 pitot), static and total pressure. `meta`
    rows: n_delta, n_flow, flow_is_beta, S*c, C_m, N, J_eq. Returns the new event count."""
    lam = par[8]
    min_cur = par[9]
    block = int(par[10])
    nw = int(par[11])
    max_change = par[12]
    step = par[13]
    hyst = par[14]
    sdt = par[15]
    order4 = par[16] == 4.0
    qbar = onboard_qbar(fs, air)
    alpha_deg = fs[2] * 57.29577951308232
    beta_deg = fs[3] * 57.29577951308232
    n_s = cur.shape[0]
    end_of_block = (sample_index + 1) % block == 0
    for i in range(n_s):
        i_hinge, i_inertia = _front_end(st, i, sample_index, cur[i], pos[i], qbar, alpha_deg,
                                        beta_deg, delta, flow, ch, meta, par, order4)
        i_model = i_hinge + i_inertia
        # damage scales the hinge load, not the rotor's inertia: regress the measured current
        # net of the inertial part on the healthy hinge current
        y = st[_FI1, i] - i_inertia
        sxy = lam * st[_SXY, i] + y * i_hinge
        sxx = lam * st[_SXX, i] + i_hinge * i_hinge
        sw = lam * st[_SW, i] + 1.0
        st[_SXY, i] = sxy
        st[_SXX, i] = sxx
        st[_SW, i] = sw
        rms = math.sqrt(sxx / sw)
        observable = rms >= min_cur and sxx > 0.0
        f_est = 1.0 - sxy / sxx if sxx > 0.0 else np.nan
        out[0, i] = i_model
        out[1, i] = f_est
        out[3, i] = 1.0 if observable else 0.0
        n_events = _stability_and_grade(st, ring, events, n_events, i, f_est, observable,
                                        end_of_block, sample_index, block, nw, max_change,
                                        step, hyst, sdt)
        out[2, i] = st[_GRADE, i]
    return n_events


def _filter_coefficients(filter_hz: float, dt_s: float, zeta: float = 0.7) -> np.ndarray:
    w = 2.0 * math.pi * filter_hz
    a = np.array([[0.0, 1.0], [-w * w, -2.0 * zeta * w]])
    b = np.array([0.0, w * w])
    aug = np.zeros((3, 3))
    aug[:2, :2] = a
    aug[:2, 2] = b
    phi = scipy.linalg.expm(aug * dt_s)
    return np.array([phi[0, 0], phi[0, 1], phi[1, 0], phi[1, 1], phi[0, 2], phi[1, 2],
                     w * w, 2.0 * zeta * w])


def grown_event_log(events: np.ndarray, n: int, n_surfaces: int) -> tuple[np.ndarray, int]:
    """The output log ``events`` (its first ``n`` rows kept) with room for at least one more
    sample's outputs (one per surface at most), and that room."""
    grown = np.zeros((max(2 * events.shape[0], n + n_surfaces), events.shape[1]))
    grown[:n] = events[:n]
    return grown, grown.shape[0] - n_surfaces


class FailureDetector:
    """Streaming detector for all of the aircraft's surfaces. Feed it samples with `update`;
    read the graded outputs from `outputs` (time_s, surface index, accepted failure rate,
    grade)."""

    def __init__(self, config: DetectorConfig, model: OnboardModel, sample_dt_s: float,
                 n_surfaces: int | None = None):
        if n_surfaces is None:  # one per surface of the onboard model
            n_surfaces = len(model.motors)
        self.config = config
        self.model = model
        self.sample_dt_s = float(sample_dt_s)
        block = config.block_samples
        nw = max(1, round(config.window_s / (block * self.sample_dt_s)))
        self.window_blocks = nw
        self._st = np.zeros((_N_STATE, n_surfaces))
        self._st[_BMIN] = np.inf
        self._st[_BMAX] = -np.inf
        self._ring = np.zeros((4, 2 * nw, n_surfaces))
        self._out = np.zeros((N_OUT, n_surfaces))
        self._out[4] = np.nan
        self._events = np.zeros((INITIAL_OUTPUT_ROWS, 4))
        filt = _filter_coefficients(config.filter_hz, self.sample_dt_s)
        self._par = np.concatenate([filt, [
            math.exp(-self.sample_dt_s / config.estimator_tau_s), config.min_current_a,
            block, nw, config.max_change, config.grade_step, config.hysteresis,
            self.sample_dt_s, config.filter_order]])
        self._meta = np.array([model.n_delta, model.n_flow, model.flow_is_beta,
                               model.area_chord_m3,
                               [m.cm_nm_per_a for m in model.motors],
                               [m.gear_ratio for m in model.motors],
                               [m.j_eq_kgm2 for m in model.motors]], dtype=np.float64)
        self._robust = config.method == "robust"
        if self._robust:
            from .robust import N_STATE, robust_parameters

            self._st = np.zeros((N_STATE, n_surfaces))
            self._par = robust_parameters(config, self._par, self.sample_dt_s)
            design = np.array([[m.travel_rad for m in model.motors],
                               [m.supply_v for m in model.motors],
                               [m.ra_ohm for m in model.motors],
                               [m.ce_v_s_per_rad for m in model.motors]])
            self._meta = np.vstack([self._meta, design])
        self.probe_rad = None
        pc = config.probe
        if pc is not None:
            if len(model.surfaces) != n_surfaces or len(model.axes) != n_surfaces:
                raise ValueError("probing needs the onboard model's surface names and axes "
                                 "(OnboardModel.from_aircraft)")
            if pc.surfaces is not None:
                probed = pc.surfaces
            elif pc.when == "always":
                probed = list(model.surfaces)
            else:
                probed = [s for s, axis in zip(model.surfaces, model.axes) if axis == "yaw"]
            self._probe_always = pc.when == "always"
            # The probe offset this sample asks the flight computer to add to each
            # surface's command [rad]; the command path (not the detector) adds it.
            self.probe_rad = np.zeros(n_surfaces)
            self._probe_mask = np.array([s in probed for s in model.surfaces])
            self._probe_amp = math.radians(pc.amplitude_deg)
            self._probe_n = max(2, round(1.0 / (pc.frequency_hz * self.sample_dt_s)))
            self._probe_sin = np.sin(2.0 * math.pi * np.arange(self._probe_n) / self._probe_n)
            # A left/right pair is probed so that its moments about its own axis cancel:
            # deflected positive (trailing edge down) together, elevators pitch the same
            # way, so they are probed in antiphase (manifest order alternates the sign);
            # ailerons roll opposite ways, so they are probed in phase (a symmetric, flap-like
            # input whose lift and pitch the elevators trim out), unless roll_pairs asks for
            # antiphase (a roll input, for the jam probe). The pair's probe costs the flight
            # its small cross-axis terms, not an input about the axis it controls.
            seen: dict[str, int] = {}
            sign = []
            for axis in model.axes:
                mirrored = axis in MIRRORED_MOMENT_AXES and pc.roll_pairs == "in_phase"
                alternate = not mirrored and seen.get(axis, 0) % 2
                sign.append(-1.0 if alternate else 1.0)
                seen[axis] = seen.get(axis, 0) + 1
            self._probe_sign = np.array(sign)
            self._probe_lam = math.exp(-self.sample_dt_s / PROBE_LOAD_TAU_S)
            self._probe_load = np.zeros(n_surfaces)
            self._probe_on = np.zeros(n_surfaces, dtype=bool)
            # the robust kernel's rows the probe reads (a 10 % step resolved) and writes (the
            # surface probed, so it waits for its slope), None where they do not apply
            self._resolved_row = self._probed_row = None
            if self._robust:
                from .robust import _PROBED, _RESOLVED

                self._resolved_row = _RESOLVED
                if pc.grade_from_slope:
                    self._probed_row = _PROBED
        # q-bar source and this sample's pressures, handed to the kernels in one array
        self._air = np.array([float(QBAR_SOURCES.index(config.qbar_source)), np.nan, np.nan])
        self._pitot = config.qbar_source == "pitot"
        from . import bundles

        # the arrays every sample's kernel call needs, in one buffer (see bundles); the
        # attributes become views of it, the model's tables are copied in
        # (and the counters: outputs so far, samples so far, which the kernels advance)
        self._buf, (self._st, self._ring, self._out, self._air, _, _, _, self._meta,
                    self._par, self._count) = bundles.pack([
                        self._st, self._ring, self._out, self._air, model.delta_deg,
                        model.flow_deg, model.ch, self._meta, self._par, np.zeros(2)])
        self._kernel = bundles.robust_sample if self._robust else bundles.paper_sample
        self.view = {"current_model_a": self._out[0], "failure_est": self._out[1],
                     "grade": self._out[2], "observable": self._out[3],
                     "noise_3sigma": self._out[4]}
        if self._robust:
            from .robust import _SUSPECT, _UNC

            self.view["calibration_suspect"] = self._st[_SUSPECT]
            self.view["uncertainty"] = self._st[_UNC]
        else:  # the paper's method calibrates nothing
            self.view["calibration_suspect"] = np.zeros(self._out.shape[1])
        # beyond this many outputs the log may lack room for one more sample's (_make_room)
        self._room = self._events.shape[0] - n_surfaces
        self._make_room()  # before the first sample too: the kernels never check

    @property
    def _n_events(self) -> int:
        """Graded outputs so far."""
        return int(self._count[0])

    @property
    def _k(self) -> int:
        """Samples consumed so far."""
        return int(self._count[1])

    def update(self, current_a: np.ndarray, position_rad: np.ndarray,
               flight_state: np.ndarray, pitot_pa: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
        """Consume one sample (SI; ``pitot_pa`` the measured static and total pressure,
        needed with ``qbar_source: pitot``). Returns views of this sample's outputs per
        surface (reused buffers: copy to keep)."""
        if self._pitot:
            self._set_pressures(pitot_pa)
        if self._kernel(self._buf, self._events, current_a, position_rad,
                        flight_state) > self._room:
            self._make_room()
        if self.probe_rad is not None:
            self._probe_step()
        return self.view

    def _set_pressures(self, pitot_pa: np.ndarray | None) -> None:
        """Before a sample's kernel call, with the pitot's q-bar: this sample's pressures."""
        if pitot_pa is None:
            raise ValueError("qbar_source 'pitot' needs the sample's pitot_pa")
        self._air[1] = pitot_pa[0]
        self._air[2] = pitot_pa[1]

    def _make_room(self) -> None:
        """Grow the output log when it is short of room for the next sample's outputs (one
        per surface at most), never dropping one."""
        n = self._n_events
        if n <= self._room:
            return
        self._events, self._room = grown_event_log(self._events, n, self._out.shape[1])

    def _probe_step(self) -> None:
        """Probe a surface while the slow mean of its model current (the probe's own
        zero-mean part filtered out) is below min_current_a, and, with the robust method,
        also while it does not resolve a step of resolve_step (calibrating, or its estimate
        too noisy: a rudder whose load swings through zero in a bank sine); switched only at
        the start of a period, so every excitation is whole periods of a zero-mean sine.
        With ``when: always`` every listed surface is probed from the first sample on."""
        k = self._k - 1  # the sample the kernel just consumed
        lam = self._probe_lam
        self._probe_load *= lam
        self._probe_load += (1.0 - lam) * self._out[0]
        j = k % self._probe_n
        if j == 0 and self._probe_always:
            self._probe_on[:] = self._probe_mask
        elif j == 0:
            need = np.abs(self._probe_load) < self.config.min_current_a
            if self._resolved_row is not None:
                need |= self._st[self._resolved_row] == 0.0
            self._probe_on[:] = self._probe_mask & need
            if k == 0:
                self._probe_on[:] = False  # no load known yet
        self.probe_rad[:] = self._probe_on * self._probe_sign * (self._probe_amp
                                                                 * self._probe_sin[j])
        if self._probed_row is not None:
            self._st[self._probed_row] = self._probe_on

    @property
    def probing(self) -> np.ndarray | None:
        """Which surfaces the probe excites this sample (None: no probing configured)."""
        return self._probe_on if self.probe_rad is not None else None

    @property
    def calibration_suspect_s(self) -> np.ndarray:
        """Per surface, the time its calibration was found suspect [s] (NaN: it was not;
        always NaN with the paper's method)."""
        if not self._robust:
            return np.full(self._out.shape[1], np.nan)
        from .robust import _SUSPECT, _SUSPECT_T

        return np.where(self._st[_SUSPECT] > 0.0, self._st[_SUSPECT_T], np.nan)

    @property
    def outputs(self) -> list[tuple[float, int, float, float]]:
        """Graded-output changes so far: (time_s, surface index, accepted value, grade).
        Times count from the first sample."""
        return [(float(t), int(i), float(v), float(g))
                for t, i, v, g in self._events[:self._n_events]]
