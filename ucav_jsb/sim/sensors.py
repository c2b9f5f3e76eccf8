"""What the hardware-in-the-loop rig measures: armature current, deflection, flight state.

This is the boundary between the truth side (JSBSim + actuator physics) and the detector: the
detector sees only what a :class:`SensorSuite` returns. Pure numpy; no jsbsim import.

Signal chains (one per channel, all vectorised over channels)
-------------------------------------------------------------
Armature current, per surface (the paper's "voltage across a sampling resistor" into an AD port)::

    I [A] --R_s--> V_s = I*R_s --gain--> V_adc = gain*V_s --(+ noise_v)--> ADC --> code
    I_meas = code * LSB_v / (gain * R_s)

Deflection, per surface (potentiometer)::

    delta [rad] --(+ noise)--> 12-bit quantiser over +-travel --> delta_meas

Flight state (air data + attitude + rate gyros): additive white Gaussian noise, no quantisation,
no lag (a first-order lag was deliberately left out; see the brief).

Pitot-static pressures (static, then total, of the true day; :attr:`Sample.pitot_pa`)::

    p [Pa] --(first-order lag lag_s, optional)--> (+ noise) --> p_meas

They travel beside the flight state, not in it, so every consumer of the 10-element flight
state sees what it saw before. With ``lag_s > 0`` a pressure at step k depends on the inputs
at every sample before it.

Rate gyro, the body rates p, q, r (:attr:`Sample.gyro_rad_s`, :class:`GyroModel`)::

    omega [rad/s] --(+ constant bias b0 + bias random walk b(t) + white noise)--> omega_meas

Beside the flight state as well, and not recorded in the time series: the flight state's own
rates keep their white ``air_data`` noise, so a flight's record is what it was without it.

Quantiser convention (shared by the ADC and the potentiometer)
---------------------------------------------------------------
A bipolar ``bits``-bit converter over +-``range`` has ``LSB = 2*range / 2**bits`` and two's
complement codes ``-2**(bits-1) .. 2**(bits-1)-1``; it rounds to the nearest code (mid-tread,
ties to even via ``np.rint``) and saturates at the end codes. So the negative full scale is
exactly ``-range`` and the positive full scale is ``range - LSB``, as on a real converter
(the DS1104's 16-bit channels read +10 V as 32767 counts = 9.99969 V). In amps the current
channel saturates at ``-range/(gain*R_s)`` and ``(range - LSB)/(gain*R_s)``.

Defaults and their basis: ``ucav_jsb.config.sensors``, where the settings are defined.

Sampling
--------
The suite is called every lockstep step (index k, time k*dt). With ``sample_period_s = n*dt``
a sample is due at steps 0, n, 2n, ...; otherwise :meth:`SensorSuite.sample` returns None.
``n`` must be an integer (within 1e-9 relative), else ValueError: a non-integer ratio would
give a jittering sample clock that the real rig's fixed-rate AD interrupt does not have.

Determinism and speed
---------------------
Noise for sample number ``m = k // n`` comes from row ``m % 1024`` of block ``m // 1024``;
each block is one ``standard_normal((1024, 20))`` draw from a ``numpy.random.Generator``
seeded by ``SeedSequence(seed, spawn_key=(SENSOR_STREAM_TAG, block))``. The measured value at
step k therefore depends only on (seed, k, inputs at k): not on how many calls came before,
nor on any other consumer of the scenario seed. (Bit-identical across numpy versions is not
promised by numpy for ``Generator`` methods; within one environment it is.)
The pitot-static noise comes from its own stream, ``spawn_key=(PITOT_STREAM_TAG, block)``,
``standard_normal((1024, 2))``: adding the probe left every draw of the 20 older channels
exactly as it was. The gyro's likewise: ``spawn_key=(GYRO_STREAM_TAG, block)``,
``standard_normal((1024, 6))`` (white noise, then the walk's increments, per axis), and its
constant bias one ``standard_normal(3)`` of ``spawn_key=(GYRO_BIAS_TAG,)``. Its random walk
at sample m sums every increment before it, so its blocks are made in order (a block asked
for out of order is made after the ones before it): still a function of (seed, m) alone.

The hot path does no rng call and allocates no array: it is one compiled call
(``sample_packed``) on the suite's preallocated buffers, which the lockstep's own step kernel
makes itself. **The returned Sample and its arrays are reused buffers owned by the
suite and overwritten by the next due sample** (the arrays are read-only views). Call
:meth:`Sample.copy` to keep one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ucav_jsb.config.sensors import SensorConfig, lsb_v
from ucav_jsb.fields import require_positive
from ucav_jsb.config.plant import CurrentSensorDeparture, PotentiometerDeparture

from .packed import pack, unpack, view1, view2

__all__ = ["FLIGHT_STATE_FIELDS", "GYRO_FIELDS", "NOISE_BLOCK_SAMPLES", "PITOT_FIELDS",
           "GyroModel", "Sample",
           "SensorConfig", "SensorSuite", "adc_quantise", "lsb_v"]

FLIGHT_STATE_FIELDS: tuple[str, ...] = (
    "altitude_m",
    "airspeed_mps",
    "alpha_rad",
    "beta_rad",
    "phi_rad",
    "theta_rad",
    "psi_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
)

PITOT_FIELDS: tuple[str, ...] = ("static_pressure_pa", "total_pressure_pa")
GYRO_FIELDS: tuple[str, ...] = ("p_rad_s", "q_rad_s", "r_rad_s")
# where the true body rates sit in the flight state
_RATE0 = FLIGHT_STATE_FIELDS.index("p_rad_s")

N_FLIGHT: int = len(FLIGHT_STATE_FIELDS)
# Channel layout of the noise block and the working buffer: currents, positions, flight state.

# Fixed (never configurable): the noise a given sample gets must depend on the seed alone.
NOISE_BLOCK_SAMPLES: int = 1024
# Spawn-key tag that keeps the sensor stream apart from other users of the same scenario seed
# (a plain SeedSequence(seed).spawn() would otherwise hand out keys (0,), (1,), ...).
SENSOR_STREAM_TAG: int = 0x5E75
# The pitot-static probe's own stream: drawing its noise from the block above would have
# changed the draws of every older channel.
PITOT_STREAM_TAG: int = 0x9170
# The gyro's streams: per-block noise and walk increments, and the one draw of its bias.
GYRO_STREAM_TAG: int = 0x6720
GYRO_BIAS_TAG: int = 0x6B1A
# Tolerance on sample_period_s / dt_s being an integer (dimensionless, relative).
_RATIO_TOL: float = 1e-9

_DEG = math.pi / 180.0



# --------------------------------------------------------------------------------------------
# Quantiser helpers
# --------------------------------------------------------------------------------------------


def adc_quantise(v: np.ndarray | float, bits: int, range_v: float) -> np.ndarray:
    """Quantise voltage(s) as a bipolar two's-complement ADC over +-``range_v`` would.

    Rounds to the nearest code (ties to even), saturates at codes ``-2**(bits-1)`` and
    ``2**(bits-1) - 1``, and returns the code's voltage (so ``-range_v .. range_v - LSB``).
    Not used in the hot loop (which works in code units directly) but the same arithmetic.
    """
    lsb = lsb_v(bits, range_v)
    half = float(2 ** (bits - 1))
    code = np.clip(np.rint(np.asarray(v, dtype=np.float64) / lsb), -half, half - 1.0)
    return code * lsb


# --------------------------------------------------------------------------------------------
# Samples and the suite
# --------------------------------------------------------------------------------------------


@dataclass(slots=True)
class Sample:
    """One sensor sample, in SI units.

    **Reused buffer**: the Sample a :class:`SensorSuite` returns is the same object every time,
    and its arrays are read-only views into the suite's working buffer; the next due sample
    overwrites them in place. Use :meth:`copy` to keep a sample beyond the current step.
    """

    time_s: float
    current_a: np.ndarray  # one per surface, the aircraft manifest order
    position_rad: np.ndarray  # one per surface, the aircraft manifest order
    flight_state: np.ndarray  # (10,) in FLIGHT_STATE_FIELDS order
    pitot_pa: np.ndarray  # (2,) in PITOT_FIELDS order; NaN when the rig gave no pressures
    gyro_rad_s: np.ndarray  # (3,) the rate gyro's p, q, r (GYRO_FIELDS order)

    def copy(self) -> Sample:
        """A detached snapshot with fresh, writeable arrays."""
        return Sample(
            time_s=self.time_s,
            current_a=self.current_a.copy(),
            position_rad=self.position_rad.copy(),
            flight_state=self.flight_state.copy(),
            pitot_pa=self.pitot_pa.copy(),
            gyro_rad_s=self.gyro_rad_s.copy(),
        )


class GyroModel:
    """The error of a three-axis rate gyro sampled every ``period_s``, per sample m:

        e[m] = b0 + w[m] + sum_{j <= m} u[j],   b0 ~ N(0, bias^2),
        w[m] ~ N(0, N^2 / T),   u[j] ~ N(0, K^2 T)

    with N the white rate noise's density (angle random walk), K the bias's rate random walk
    and T the period, all per axis and independent. Its Allan deviation is N / sqrt(tau)
    from the white part and K sqrt(tau / 3) from the walk (IEEE Std 952-1997, annex C).
    ``block(j)`` gives the errors of samples j*NOISE_BLOCK_SAMPLES onwards (rad/s, a reused
    buffer); the draws are the module docstring's."""

    def __init__(self, config, period_s: float, seed: int) -> None:
        require_positive("period_s", period_s)
        self.seed = seed
        self.white_sigma_rad_s = config.noise_dps * _DEG / math.sqrt(period_s)
        self.walk_sigma_rad_s = config.bias_walk_dps_per_sqrt_s * _DEG * math.sqrt(period_s)
        ss = np.random.SeedSequence(seed, spawn_key=(GYRO_BIAS_TAG,))
        self.bias_rad_s = (np.random.Generator(np.random.PCG64(ss)).standard_normal(3)
                           * config.bias_dps * _DEG)
        self._draw = np.empty((NOISE_BLOCK_SAMPLES, 2 * len(GYRO_FIELDS)))
        self._error = np.empty((NOISE_BLOCK_SAMPLES, len(GYRO_FIELDS)))
        self._index = -1  # the block in _error
        self._walk = np.zeros(len(GYRO_FIELDS))  # the walk after the last block made

    def block(self, block_index: int) -> np.ndarray:
        """The errors of samples ``block_index * NOISE_BLOCK_SAMPLES`` onwards, (1024, 3)."""
        if block_index < self._index + 1:  # asked for an earlier block: start again
            self._index = -1
            self._walk[:] = 0.0
        while self._index < block_index:
            self._index += 1
            ss = np.random.SeedSequence(self.seed, spawn_key=(GYRO_STREAM_TAG, self._index))
            np.random.Generator(np.random.PCG64(ss)).standard_normal(out=self._draw)
            n = len(GYRO_FIELDS)
            walk = np.cumsum(self._draw[:, n:], axis=0)
            walk *= self.walk_sigma_rad_s
            walk += self._walk
            self._walk[:] = walk[-1]
            np.multiply(self._draw[:, :n], self.white_sigma_rad_s, out=self._error)
            self._error += walk
            self._error += self.bias_rad_s
        return self._error

    def series(self, n_samples: int) -> np.ndarray:
        """The errors of the first ``n_samples`` samples, (n_samples, 3), a new array."""
        n_blocks = -(-n_samples // NOISE_BLOCK_SAMPLES)
        out = np.empty((n_blocks * NOISE_BLOCK_SAMPLES, len(GYRO_FIELDS)))
        for j in range(n_blocks):
            out[j * NOISE_BLOCK_SAMPLES:(j + 1) * NOISE_BLOCK_SAMPLES] = self.block(j)
        return out[:n_samples]


@njit(cache=True, nogil=True)
def _measure(buf, current_a, position_rad, flight_state, noise_block, row, consts):
    """One sample into `buf`: [currents | positions] through the quantiser in code units
    (noise added before quantisation, saturation at the end codes), then the flight state
    with additive noise. consts rows: in_scale (x the plant's gain), out_scale, code_lo,
    code_hi, the plant's offset in codes. Compiled: numpy's per-call overhead on 20 elements
    cost ~4 us a sample."""
    n_s = current_a.shape[0]
    noise = noise_block[row]
    for j in range(2 * n_s):
        x = current_a[j] if j < n_s else position_rad[j - n_s]
        c = np.rint(x * consts[0, j] + consts[4, j] + noise[j])
        if c < consts[2, j]:
            c = consts[2, j]
        elif c > consts[3, j]:
            c = consts[3, j]
        buf[j] = c * consts[1, j]
    q = 2 * n_s
    for j in range(flight_state.shape[0]):
        buf[q + j] = flight_state[j] + noise[q + j]


def _sample_ratio(sample_period_s: float | None, dt_s: float) -> int:
    """Steps per sample; ValueError unless sample_period_s is an integer multiple of dt_s."""
    if sample_period_s is None:
        return 1
    ratio = sample_period_s / dt_s
    n = round(ratio)
    if n < 1 or abs(ratio - n) > _RATIO_TOL * max(1.0, float(n)):
        raise ValueError(
            f"sample_period_s ({sample_period_s!r}) must be a positive integer multiple of the "
            f"lockstep dt_s ({dt_s!r}); the ratio is {ratio!r}"
        )
    return int(n)


class SensorSuite:
    """Samples true current, deflection and flight state as the rig's AD ports would.

    Call :meth:`sample` every lockstep step. See the module docstring for the signal chains,
    defaults, determinism and the reused-buffer contract.
    """

    def __init__(self, config: SensorConfig, travel_rad: np.ndarray, dt_s: float,
                 current_departure: CurrentSensorDeparture | None = None,
                 position_departure: PotentiometerDeparture | None = None) -> None:
        """``current_departure`` / ``position_departure``: the sensors as built (the scenario's
        ``plant.current_sensor`` / ``plant.potentiometer``): measured = gain x true + offset
        ahead of the converter. None: as designed."""
        require_positive("dt_s", dt_s)
        travel = np.array(travel_rad, dtype=np.float64)
        if travel.ndim != 1 or travel.shape[0] < 1:
            raise ValueError(f"travel_rad must be one value per surface, got shape "
                             f"{travel.shape}")
        # Channel layout: currents, positions (both quantised), then the flight state.
        n_s = travel.shape[0]
        n_q = 2 * n_s
        n_ch = n_q + N_FLIGHT
        if not np.all(np.isfinite(travel)) or np.any(travel <= 0):
            raise ValueError(f"travel_rad must be finite and > 0, got {travel.tolist()}")

        self.config = config
        self.dt_s = float(dt_s)
        self.travel_rad = travel
        self.steps_per_sample = _sample_ratio(config.sample_period_s, self.dt_s)

        cur = config.current
        pos = config.position
        cur_lsb_v = lsb_v(cur.adc_bits, cur.adc_range_v)
        pos_lsb_rad = 2.0 * travel / float(2**pos.bits)  # (5,)

        # The quantised channels (currents then positions) are processed in code units:
        #   code = clip(rint(x * in_scale + noise_codes), lo, hi);  x_meas = code * out_scale
        # so the per-sample work is a handful of in-place ufuncs and no division.
        cur_codes_per_a = cur.volts_per_amp / cur_lsb_v
        self._in_scale = np.concatenate([np.full(n_s, cur_codes_per_a), 1.0 / pos_lsb_rad])
        self._out_scale = 1.0 / self._in_scale
        self._out_scale[:n_s] = cur_lsb_v / cur.volts_per_amp  # exact LSB in amps
        self._out_scale[n_s:] = pos_lsb_rad
        half_cur = float(2 ** (cur.adc_bits - 1))
        half_pos = float(2 ** (pos.bits - 1))
        self._code_lo = np.concatenate(
            [np.full(n_s, -half_cur), np.full(n_s, -half_pos)]
        )
        self._code_hi = np.concatenate(
            [np.full(n_s, half_cur - 1.0), np.full(n_s, half_pos - 1.0)]
        )

        # Noise sigma per channel: in codes for the quantised channels, SI for flight state.
        self._sigma = np.concatenate(
            [
                np.full(n_s, cur.noise_v_rms / cur_lsb_v),
                (pos.noise_deg_rms * _DEG) / pos_lsb_rad,
                config.air_data.sigma_si(),
            ]
        )

        # The plant's gain and offset act ahead of the converter, in its code units. The
        # design values (gain 1, offset 0) leave every code exactly as without them.
        cd = current_departure or CurrentSensorDeparture()
        pd = position_departure or PotentiometerDeparture()
        gain = np.concatenate([np.full(n_s, cd.gain), np.full(n_s, pd.gain)])
        offset = np.concatenate([np.full(n_s, cd.offset_a),
                                 np.full(n_s, pd.offset_deg * _DEG)])
        consts = np.vstack([self._in_scale * gain, self._out_scale, self._code_lo,
                            self._code_hi, offset * self._in_scale])
        self._block_index = -1  # no block generated yet
        pit = config.pitot
        self._pitot_sigma = pit.sigma_pa()
        self._pitot_block_index = -1
        # exact discretisation of the lag at the sample period for an input held over it
        period_s = self.steps_per_sample * self.dt_s
        pitot_gain = 1.0 if pit.lag_s == 0.0 else -math.expm1(-period_s / pit.lag_s)
        self.gyro = GyroModel(config.gyro, period_s, config.seed)
        n_p, n_g = len(PITOT_FIELDS), len(GYRO_FIELDS)
        # Every array the sample kernel reads or writes, in one buffer (ucav_jsb.sim.packed):
        # the lockstep's step kernel takes it as one argument. The pitot lag's state starts
        # unset (its first sample settles it on its input).
        par = np.zeros(N_PAR)
        par[P_STEPS_PER_SAMPLE] = self.steps_per_sample
        par[P_PITOT_GAIN] = pitot_gain
        packed, _ = pack([np.zeros(n_ch), consts, np.zeros((NOISE_BLOCK_SAMPLES, n_ch)),
                          np.zeros((NOISE_BLOCK_SAMPLES, n_p)), np.full(n_p, np.nan),
                          np.zeros(N_PITOT_STATE), self.gyro.block(0), np.zeros(n_g), par])
        self._gyro_block_index = 0
        self.move_to(packed)

    def move_to(self, packed: np.ndarray) -> None:
        """Keep the suite's arrays in ``packed`` from now on: a copy of its packed buffer (the
        lockstep moves it into the one buffer its step kernel takes)."""
        self._packed = packed
        (self._buf, self._consts, self._noise, self._pitot_noise, self._pitot_buf,
         self._pitot_state, self._gyro_error, self._gyro_buf, self._par) = unpack(packed, N_SLOTS)
        n_s = self.travel_rad.shape[0]
        n_q = 2 * n_s
        # Views of the working buffer: writeable ones for the suite, read-only ones for Sample.
        self._w_cur = self._buf[:n_s]
        self._w_pos = self._buf[n_s:n_q]
        self._w_q = self._buf[:n_q]
        self._w_flight = self._buf[n_q:]
        ro = self._buf.view()
        ro.flags.writeable = False
        pro = self._pitot_buf.view()
        pro.flags.writeable = False
        gro = self._gyro_buf.view()
        gro.flags.writeable = False
        self._sample = Sample(
            time_s=0.0,
            current_a=ro[:n_s],
            position_rad=ro[n_s:n_q],
            flight_state=ro[n_q:],
            pitot_pa=pro,
            gyro_rad_s=gro,
        )

    # -- noise ---------------------------------------------------------------------------

    def _load_block(self, block_index: int) -> None:
        """Fill the noise block for samples [block_index*1024, (block_index+1)*1024)."""
        ss = np.random.SeedSequence(self.config.seed, spawn_key=(SENSOR_STREAM_TAG, block_index))
        rng = np.random.Generator(np.random.PCG64(ss))
        rng.standard_normal(out=self._noise)
        self._noise *= self._sigma
        self._block_index = block_index

    def _load_pitot_block(self, block_index: int) -> None:
        ss = np.random.SeedSequence(self.config.seed, spawn_key=(PITOT_STREAM_TAG, block_index))
        np.random.Generator(np.random.PCG64(ss)).standard_normal(out=self._pitot_noise)
        self._pitot_noise *= self._pitot_sigma
        self._pitot_block_index = block_index

    def prepare(self, step_index: int) -> int:
        """Make the noise of the sample at ``step_index`` ready (its blocks of every stream);
        returns the first step whose sample needs other blocks. For a caller that runs the
        sample kernel itself (the lockstep's step kernel, ``sample_packed``)."""
        block = (step_index // self.steps_per_sample) // NOISE_BLOCK_SAMPLES
        self._prepare_blocks(block)
        return (block + 1) * NOISE_BLOCK_SAMPLES * self.steps_per_sample

    def _prepare_blocks(self, block: int) -> None:
        if block != self._block_index:
            self._load_block(block)
        if block != self._pitot_block_index:
            self._load_pitot_block(block)
        if block != self._gyro_block_index:
            self._gyro_error[:] = self.gyro.block(block)
            self._gyro_block_index = block

    def sample_at(self, step_index: int) -> Sample:
        """The suite's Sample, stamped with the time of ``step_index``, after the sample
        kernel measured it."""
        s = self._sample
        s.time_s = step_index * self.dt_s
        return s

    # -- per step ------------------------------------------------------------------------

    def due(self, step_index: int) -> bool:
        """True when a sample is taken at lockstep step ``step_index``."""
        return step_index % self.steps_per_sample == 0

    def sample(
        self,
        step_index: int,
        current_a: np.ndarray,
        position_rad: np.ndarray,
        flight_state: np.ndarray,
        pitot_pa=None,
    ) -> Sample | None:
        """Measure the true signals at step ``step_index``; None when no sample is due.

        ``current_a`` and ``position_rad`` have one value per surface (travel_rad order),
        ``flight_state`` shape (10,) in FLIGHT_STATE_FIELDS order, ``pitot_pa`` the true
        (static, total) pressure or None (then the sample's ``pitot_pa`` is NaN), all SI.
        Shapes are not re-checked here (hot path) beyond what numpy's slice assignment
        enforces. Returns the suite's reused Sample.
        """
        if step_index < 0:
            raise ValueError(f"step_index must be >= 0, got {step_index}")
        m, rem = divmod(step_index, self.steps_per_sample)
        if rem:
            return None
        block, row = divmod(m, NOISE_BLOCK_SAMPLES)
        self._prepare_blocks(block)
        if pitot_pa is None:
            sample_packed(self._packed, current_a, position_rad, flight_state, math.nan,
                          math.nan, False, row)
        else:
            sample_packed(self._packed, current_a, position_rad, flight_state,
                          float(pitot_pa[0]), float(pitot_pa[1]), True, row)
        return self.sample_at(step_index)


# The suite's buffer's slots, in the order SensorSuite packs them; its scalar parameters and
# the pitot lag's state, by name.
(S_BUF, S_CONSTS, S_NOISE, S_PITOT_NOISE, S_PITOT_BUF, S_PITOT_STATE, S_GYRO_ERROR,
 S_GYRO_BUF, S_PAR) = range(9)
N_SLOTS = 9
P_STEPS_PER_SAMPLE, P_PITOT_GAIN = range(2)
N_PAR = 2
PITOT_SET, PITOT_STATIC, PITOT_TOTAL = range(3)  # whether the lag has a state yet, its state
N_PITOT_STATE = 3


@njit(cache=True, nogil=True, inline="always")
def sample_packed(sbuf, current_a, position_rad, flight_state, static_pa, total_pa,
                  has_pitot, row):
    """One sample into the suite's packed buffer: the quantised channels and the flight state
    (``_measure``), the pitot-static pressures through their lag plus noise (NaN when
    ``has_pitot`` is False; the lag then keeps its state) and the gyro's rates, all from
    noise row ``row`` of the blocks ``SensorSuite.prepare`` made ready."""
    _measure(view1(sbuf, S_BUF), current_a, position_rad, flight_state, view2(sbuf, S_NOISE),
             row, view2(sbuf, S_CONSTS))
    pitot = view1(sbuf, S_PITOT_BUF)
    if has_pitot:
        st = view1(sbuf, S_PITOT_STATE)
        if st[PITOT_SET] == 0.0:
            st[PITOT_SET] = 1.0
            st[PITOT_STATIC] = static_pa
            st[PITOT_TOTAL] = total_pa
        else:
            g = view1(sbuf, S_PAR)[P_PITOT_GAIN]
            st[PITOT_STATIC] += g * (static_pa - st[PITOT_STATIC])
            st[PITOT_TOTAL] += g * (total_pa - st[PITOT_TOTAL])
        noise = view2(sbuf, S_PITOT_NOISE)[row]
        pitot[0] = st[PITOT_STATIC] + noise[0]
        pitot[1] = st[PITOT_TOTAL] + noise[1]
    else:
        pitot[0] = math.nan
        pitot[1] = math.nan
    gyro = view1(sbuf, S_GYRO_BUF)
    err = view2(sbuf, S_GYRO_ERROR)[row]
    for j in range(gyro.shape[0]):
        gyro[j] = flight_state[_RATE0 + j] + err[j]
