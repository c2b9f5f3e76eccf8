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

Quantiser convention (shared by the ADC and the potentiometer)
---------------------------------------------------------------
A bipolar ``bits``-bit converter over +-``range`` has ``LSB = 2*range / 2**bits`` and two's
complement codes ``-2**(bits-1) .. 2**(bits-1)-1``; it rounds to the nearest code (mid-tread,
ties to even via ``np.rint``) and saturates at the end codes. So the negative full scale is
exactly ``-range`` and the positive full scale is ``range - LSB``, as on a real converter
(the DS1104's 16-bit channels read +10 V as 32767 counts = 9.99969 V). In amps the current
channel saturates at ``-range/(gain*R_s)`` and ``(range - LSB)/(gain*R_s)``.

Defaults and their basis
------------------------
Current sensing (:class:`CurrentSensorConfig`):

- ``sampling_resistor_ohm = 0.1`` -- assumption. Small against the paper's armature resistance
  R_a = 13 ohm (adds < 1 % to the loop resistance, so it does not change the motor dynamics).
- ``amplifier_gain = 4`` V/V -- assumption. With R_s = 0.1 ohm gives 0.4 V/A, so the +-10 V
  ADC spans +-25 A, above the 20.8 A stall current U/R_a of the paper's motor on the 270 V
  bus the actuators use (aircraft/ucav/actuators.yaml): no transient clips.
- ``adc_bits = 16``, ``adc_range_v = 10`` (+-10 V) -- the dSPACE DS1104's 16-bit ADC channels
  (the paper's rig ran on a dSPACE board). LSB = 0.305 mV = 0.763 mA.
- ``noise_v_rms = 1e-3`` V rms at the ADC input -- assumption (about 3 LSB of the 16-bit
  converter; a plausible figure for an amplified, shielded analogue line into a lab ADC).
  It is added before quantisation, so it also dithers the quantiser.

Deflection sensing (:class:`PositionSensorConfig`):

- ``noise_deg_rms = 0.01`` deg -- NASA GTM published surface-position sensor noise.
- ``bits = 12`` over each surface's +-travel -- assumption (a 12-bit AD path for the pot, as
  the DS1104's 12-bit channels). Travel is passed per surface; :data:`DEFAULT_TRAVEL_RAD`
  is elevators +-25 deg, ailerons +-20 deg, rudder +-30 deg. Note the positive end stop
  reads ``travel - LSB`` (0.012 deg short for a 25 deg surface), per the convention above.

Flight state (:class:`AirDataConfig`), 1-sigma Gaussian:

- alpha 0.031 deg, beta 0.033 deg -- NASA GTM simulation sensor noise
  (Jordan et al. / Cunningham et al., AIAA).
- attitude (phi, theta, psi) 0.05 deg -- assumption.
- body rates (p, q, r) 0.05 deg/s -- assumption.
- true airspeed 0.3 m/s -- assumption.
- altitude 1.0 m -- assumption.

Angles are not re-wrapped after noise is added (psi near +-pi or 0/2pi may step across the
wrap by a noise sigma); consumers must treat psi as an angle, as they would for the truth.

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

The hot path does no rng call and allocates no array: it runs ~10 small in-place ufuncs on
preallocated buffers. **The returned Sample and its arrays are reused buffers owned by the
suite and overwritten by the next due sample** (the arrays are read-only views). Call
:meth:`Sample.copy` to keep one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
from numba import njit

from ucav_jsb.surfaces import SURFACES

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

N_SURFACES: int = len(SURFACES)
N_FLIGHT: int = len(FLIGHT_STATE_FIELDS)
# Channel layout of the noise block and the working buffer: currents, positions, flight state.
_N_QUANTISED: int = 2 * N_SURFACES
_N_CHANNELS: int = _N_QUANTISED + N_FLIGHT

# Fixed (never configurable): the noise a given sample gets must depend on the seed alone.
NOISE_BLOCK_SAMPLES: int = 1024
# Spawn-key tag that keeps the sensor stream apart from other users of the same scenario seed
# (a plain SeedSequence(seed).spawn() would otherwise hand out keys (0,), (1,), ...).
SENSOR_STREAM_TAG: int = 0x5E75
# Tolerance on sample_period_s / dt_s being an integer (dimensionless, relative).
_RATIO_TOL: float = 1e-9

_DEG = math.pi / 180.0

# Surface travel in SURFACES order: elevators +-25 deg, ailerons +-20 deg, rudder +-30 deg.
DEFAULT_TRAVEL_RAD: np.ndarray = np.radians([25.0, 25.0, 20.0, 20.0, 30.0])
DEFAULT_TRAVEL_RAD.flags.writeable = False


# --------------------------------------------------------------------------------------------
# Quantiser helpers
# --------------------------------------------------------------------------------------------


def lsb_v(bits: int, range_v: float) -> float:
    """One LSB of a bipolar ``bits``-bit converter spanning ``-range_v .. +range_v`` (V)."""
    return 2.0 * range_v / float(2**bits)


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
# Configuration
# --------------------------------------------------------------------------------------------


def _number_problem(
    name: str, value: Any, *, positive: bool, allow_zero: bool = False
) -> str | None:
    """Why ``value`` is not an acceptable real number for ``name``, or None if it is."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        hint = ""
        if isinstance(value, str):
            # PyYAML (YAML 1.1) reads 1e-3 as a string; it needs a dot: 1.0e-3.
            hint = " (in YAML write exponents with a dot, e.g. 1.0e-3)"
        return f"{name} must be a number, got {type(value).__name__} {value!r}{hint}"
    if not math.isfinite(value):
        return f"{name} must be finite, got {value!r}"
    if positive and not (value > 0 or (allow_zero and value == 0)):
        bound = ">= 0" if allow_zero else "> 0"
        return f"{name} must be {bound}, got {value!r}"
    return None


def _bits_problem(name: str, value: Any) -> str | None:
    # 1..31: codes stay exact in float64 and 2**(bits-1) stays a plain int everywhere.
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 31:
        return f"{name} must be an integer in 1..31, got {value!r}"
    return None


class SensorConfigError(ValueError):
    """A bad sensor configuration; ``problems`` lists every problem found, each naming its key."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = list(problems)
        super().__init__("invalid sensor configuration: " + "; ".join(self.problems))


def _raise_if(problems: list[str]) -> None:
    if problems:
        raise SensorConfigError(problems)


@dataclass(frozen=True)
class CurrentSensorConfig:
    """Sampling resistor + amplifier + ADC for armature current. Defaults: module docstring."""

    sampling_resistor_ohm: float = 0.1
    amplifier_gain: float = 4.0
    adc_bits: int = 16
    adc_range_v: float = 10.0
    noise_v_rms: float = 1e-3

    def _problems(self, prefix: str = "current.") -> list[str]:
        out = [
            _number_problem(
                prefix + "sampling_resistor_ohm", self.sampling_resistor_ohm, positive=True
            ),
            _number_problem(prefix + "amplifier_gain", self.amplifier_gain, positive=True),
            _bits_problem(prefix + "adc_bits", self.adc_bits),
            _number_problem(prefix + "adc_range_v", self.adc_range_v, positive=True),
            _number_problem(
                prefix + "noise_v_rms", self.noise_v_rms, positive=True, allow_zero=True
            ),
        ]
        return [p for p in out if p]

    def __post_init__(self) -> None:
        _raise_if(self._problems())

    @property
    def volts_per_amp(self) -> float:
        """Transimpedance from armature current to ADC input (V/A)."""
        return self.amplifier_gain * self.sampling_resistor_ohm

    @property
    def lsb_a(self) -> float:
        """One ADC LSB expressed in amps."""
        return lsb_v(self.adc_bits, self.adc_range_v) / self.volts_per_amp


@dataclass(frozen=True)
class PositionSensorConfig:
    """Potentiometer on each surface. Defaults: module docstring."""

    noise_deg_rms: float = 0.01
    bits: int = 12

    def _problems(self, prefix: str = "position.") -> list[str]:
        out = [
            _number_problem(
                prefix + "noise_deg_rms", self.noise_deg_rms, positive=True, allow_zero=True
            ),
            _bits_problem(prefix + "bits", self.bits),
        ]
        return [p for p in out if p]

    def __post_init__(self) -> None:
        _raise_if(self._problems())


@dataclass(frozen=True)
class AirDataConfig:
    """1-sigma Gaussian noise on the flight state, in user units (deg, deg/s, m/s, m)."""

    alpha_noise_deg: float = 0.031
    beta_noise_deg: float = 0.033
    attitude_noise_deg: float = 0.05
    rate_noise_dps: float = 0.05
    airspeed_noise_mps: float = 0.3
    altitude_noise_m: float = 1.0

    def _problems(self, prefix: str = "air_data.") -> list[str]:
        out = [
            _number_problem(prefix + f.name, getattr(self, f.name), positive=True, allow_zero=True)
            for f in fields(self)
        ]
        return [p for p in out if p]

    def __post_init__(self) -> None:
        _raise_if(self._problems())

    def sigma_si(self) -> np.ndarray:
        """Noise sigma per flight-state channel, in FLIGHT_STATE_FIELDS order and SI units."""
        att = self.attitude_noise_deg * _DEG
        rate = self.rate_noise_dps * _DEG
        return np.array(
            [
                self.altitude_noise_m,
                self.airspeed_noise_mps,
                self.alpha_noise_deg * _DEG,
                self.beta_noise_deg * _DEG,
                att,
                att,
                att,
                rate,
                rate,
                rate,
            ],
            dtype=np.float64,
        )


_SECTIONS: dict[str, type] = {
    "current": CurrentSensorConfig,
    "position": PositionSensorConfig,
    "air_data": AirDataConfig,
}


@dataclass(frozen=True)
class SensorConfig:
    """The whole sensor layer. ``sample_period_s=None`` samples every lockstep step."""

    current: CurrentSensorConfig = field(default_factory=CurrentSensorConfig)
    position: PositionSensorConfig = field(default_factory=PositionSensorConfig)
    air_data: AirDataConfig = field(default_factory=AirDataConfig)
    seed: int = 0
    sample_period_s: float | None = None

    def _problems(self) -> list[str]:
        out: list[str] = [
            f"{name} must be a {section_cls.__name__}, got {type(getattr(self, name)).__name__}"
            for name, section_cls in _SECTIONS.items()
            if not isinstance(getattr(self, name), section_cls)
        ]
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            # SeedSequence needs a non-negative integer.
            out.append(f"seed must be a non-negative integer, got {self.seed!r}")
        if self.sample_period_s is not None:
            p = _number_problem("sample_period_s", self.sample_period_s, positive=True)
            if p:
                out.append(p)
        return out

    def __post_init__(self) -> None:
        _raise_if(self._problems())

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any]) -> SensorConfig:
        """Build from nested dicts, e.g. ``{"seed": 1, "current": {"noise_v_rms": 0.002}}``.

        Missing keys take their defaults. Every unknown key (at any level, as a dotted path)
        and every bad value is collected and reported in one ValueError.
        """
        if not isinstance(d, Mapping):
            # ValueError, not TypeError: the CLI reports every config problem the same way.
            raise ValueError(  # noqa: TRY004
                f"sensor configuration must be a mapping, got {type(d).__name__}"
            )
        top_allowed = {"seed", "sample_period_s", *_SECTIONS}
        unknown = [str(k) for k in d if k not in top_allowed]
        bad_sections: list[str] = []
        for name, section_cls in _SECTIONS.items():
            sub = d.get(name)
            if sub is None:
                continue
            if not isinstance(sub, Mapping):
                bad_sections.append(f"{name} must be a mapping, got {type(sub).__name__}")
                continue
            allowed = {f.name for f in fields(section_cls)}
            unknown += [f"{name}.{k}" for k in sub if k not in allowed]
        if unknown:
            bad_sections.insert(0, "unknown key(s): " + ", ".join(unknown))
        _raise_if(bad_sections)

        # Build every section before raising, so all value problems are reported together.
        problems: list[str] = []
        parts: dict[str, Any] = {}
        for name, section_cls in _SECTIONS.items():
            try:
                parts[name] = section_cls(**(d.get(name) or {}))
            except SensorConfigError as exc:
                problems += exc.problems
        top = {k: d[k] for k in ("seed", "sample_period_s") if k in d}
        try:
            # Default sections here: a bad section must not hide a bad seed or period.
            cls(**top)
        except SensorConfigError as exc:
            problems += exc.problems
        _raise_if(problems)
        return cls(**parts, **top)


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
    current_a: np.ndarray  # (5,) in SURFACES order
    position_rad: np.ndarray  # (5,) in SURFACES order
    flight_state: np.ndarray  # (10,) in FLIGHT_STATE_FIELDS order

    def copy(self) -> Sample:
        """A detached snapshot with fresh, writeable arrays."""
        return Sample(
            time_s=self.time_s,
            current_a=self.current_a.copy(),
            position_rad=self.position_rad.copy(),
            flight_state=self.flight_state.copy(),
        )


@njit(cache=True, nogil=True)
def _measure(buf, current_a, position_rad, flight_state, noise_block, row, consts):
    """One sample into `buf`: [currents | positions] through the quantiser in code units
    (noise added before quantisation, saturation at the end codes), then the flight state
    with additive noise. consts rows: in_scale, out_scale, code_lo, code_hi. Compiled:
    numpy's per-call overhead on 20 elements cost ~4 us a sample."""
    n_s = current_a.shape[0]
    noise = noise_block[row]
    for j in range(2 * n_s):
        x = current_a[j] if j < n_s else position_rad[j - n_s]
        c = np.rint(x * consts[0, j] + noise[j])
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

    def __init__(self, config: SensorConfig, travel_rad: np.ndarray, dt_s: float) -> None:
        p = _number_problem("dt_s", dt_s, positive=True)
        if p:
            raise ValueError(p)
        travel = np.array(travel_rad, dtype=np.float64)
        if travel.shape != (N_SURFACES,):
            raise ValueError(f"travel_rad must have shape ({N_SURFACES},), got {travel.shape}")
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
        self._in_scale = np.concatenate([np.full(N_SURFACES, cur_codes_per_a), 1.0 / pos_lsb_rad])
        self._out_scale = 1.0 / self._in_scale
        self._out_scale[:N_SURFACES] = cur_lsb_v / cur.volts_per_amp  # exact LSB in amps
        self._out_scale[N_SURFACES:] = pos_lsb_rad
        half_cur = float(2 ** (cur.adc_bits - 1))
        half_pos = float(2 ** (pos.bits - 1))
        self._code_lo = np.concatenate(
            [np.full(N_SURFACES, -half_cur), np.full(N_SURFACES, -half_pos)]
        )
        self._code_hi = np.concatenate(
            [np.full(N_SURFACES, half_cur - 1.0), np.full(N_SURFACES, half_pos - 1.0)]
        )

        # Noise sigma per channel: in codes for the quantised channels, SI for flight state.
        self._sigma = np.concatenate(
            [
                np.full(N_SURFACES, cur.noise_v_rms / cur_lsb_v),
                (pos.noise_deg_rms * _DEG) / pos_lsb_rad,
                config.air_data.sigma_si(),
            ]
        )

        self._consts = np.vstack([self._in_scale, self._out_scale, self._code_lo,
                                  self._code_hi])
        self._noise = np.empty((NOISE_BLOCK_SAMPLES, _N_CHANNELS), dtype=np.float64)
        self._block_index = -1  # no block generated yet

        # Working buffer and its views: writeable ones for the suite, read-only ones for Sample.
        self._buf = np.zeros(_N_CHANNELS, dtype=np.float64)
        self._w_cur = self._buf[:N_SURFACES]
        self._w_pos = self._buf[N_SURFACES:_N_QUANTISED]
        self._w_q = self._buf[:_N_QUANTISED]
        self._w_flight = self._buf[_N_QUANTISED:]
        ro = self._buf.view()
        ro.flags.writeable = False
        self._sample = Sample(
            time_s=0.0,
            current_a=ro[:N_SURFACES],
            position_rad=ro[N_SURFACES:_N_QUANTISED],
            flight_state=ro[_N_QUANTISED:],
        )

    # -- noise ---------------------------------------------------------------------------

    def _load_block(self, block_index: int) -> None:
        """Fill the noise block for samples [block_index*1024, (block_index+1)*1024)."""
        ss = np.random.SeedSequence(self.config.seed, spawn_key=(SENSOR_STREAM_TAG, block_index))
        rng = np.random.Generator(np.random.PCG64(ss))
        rng.standard_normal(out=self._noise)
        self._noise *= self._sigma
        self._block_index = block_index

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
    ) -> Sample | None:
        """Measure the true signals at step ``step_index``; None when no sample is due.

        ``current_a`` and ``position_rad`` have shape (5,) in SURFACES order, ``flight_state``
        shape (10,) in FLIGHT_STATE_FIELDS order, all SI. Shapes are not re-checked here (hot
        path) beyond what numpy's slice assignment enforces. Returns the suite's reused Sample.
        """
        if step_index < 0:
            raise ValueError(f"step_index must be >= 0, got {step_index}")
        m, rem = divmod(step_index, self.steps_per_sample)
        if rem:
            return None
        block, row = divmod(m, NOISE_BLOCK_SAMPLES)
        if block != self._block_index:
            self._load_block(block)
        _measure(self._buf, current_a, position_rad, flight_state, self._noise, row,
                 self._consts)

        s = self._sample
        s.time_s = step_index * self.dt_s
        return s
