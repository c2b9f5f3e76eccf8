"""One scenario from file to output folder: the library function behind `ucav-jsb run`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .config.scenario import Scenario
from .results.files import atomic_write_text, prepare_dir, write_run
from .sim.lockstep import RunFailure, RunResult, run_scenario


@dataclass
class RunOutcome:
    result: RunResult | None
    paths: dict[str, Path]
    error: str | None


class _RunDetector:
    """Adapter between the lockstep's Sample objects and the detector."""

    def __init__(self, det, config):
        self.det = det
        self.config = config

    def update(self, sample):
        return self.det.update(sample.current_a, sample.position_rad, sample.flight_state)


def detector_factory_for(scenario: Scenario):
    """The detector the scenario asks for (None for `detector: {method: none}`): a factory the
    lockstep calls with (scenario, sensor_config, dt_s)."""
    from .detector import FailureDetector, OnboardModel

    cfg = scenario.detector
    if cfg.method == "none":
        return None

    def factory(scenario, sensor_cfg, dt_s):
        me = cfg.model_error
        model = OnboardModel.from_aircraft(scenario.aircraft_dir, me.hinge_scale,
                                           me.motor_scale)
        period = sensor_cfg.sample_period_s or dt_s
        return _RunDetector(FailureDetector(cfg, model, period), cfg)

    return factory


def _score(result: RunResult) -> RunResult:
    from .results.scoring import score_run

    det = getattr(result.detector, "inner", result.detector)
    if isinstance(det, _RunDetector):
        score_run(result, det.det.outputs, det.config)
    return result


def simulate(scenario: Scenario, detector_factory=None, progress=None) -> RunResult:
    factory = detector_factory if detector_factory is not None else detector_factory_for(scenario)
    return _score(run_scenario(scenario, factory, progress=progress))


def run_to_dir(scenario: Scenario, out_dir: Path, overwrite: bool = False,
               progress: Callable[[float], None] | None = None, plots: bool = True
               ) -> RunOutcome:
    """Run and write timeseries.csv, summary.json and the plots. Returns what was written and
    the failure, if any; setup failures still leave a summary.json saying so."""
    import json

    out_dir = prepare_dir(out_dir, overwrite)
    try:
        result = simulate(scenario, progress=progress)
    except RunFailure as exc:
        name = scenario.name or (scenario.source_path.stem if scenario.source_path else None)
        summary = {"scenario": name, "completed": False, "error": str(exc),
                   "error_time_s": exc.time_s, "sim_time_s": 0.0, "wall_time_s": None,
                   "realtime_factor": None, "trim": None, "events": [],
                   "false_alarms": []}
        p = out_dir / "summary.json"
        atomic_write_text(p, json.dumps(summary, indent=2) + "\n")
        return RunOutcome(None, {"summary": p}, str(exc))
    paths = write_run(result, out_dir)
    if plots and len(result.data):
        from .viz.run_figures import write_run_plots

        for p in write_run_plots(result, out_dir):
            paths[p.stem] = p
    return RunOutcome(result, paths, result.error)
