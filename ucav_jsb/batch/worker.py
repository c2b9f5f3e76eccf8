"""A sweep worker process: one JSON case per line on stdin, one JSON record per line back.

The protocol channel is a private duplicate of the original stdout; file descriptor 1 is
pointed at stderr, so anything JSBSim's C++ side prints cannot corrupt the protocol.
"""

from __future__ import annotations

import json
import os
import sys


def main() -> int:
    runner_path = sys.argv[1] if len(sys.argv) > 1 else "ucav_jsb.batch.runner:run_case"
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    sys.stdout = sys.stderr
    from ucav_jsb.batch.pool import _import_runner

    runner = _import_runner(runner_path)
    for line in sys.stdin:
        if not line.strip():
            continue
        case = json.loads(line)
        try:
            rec = runner(case)
        except Exception as exc:  # a runner's exception fails its case, not the worker
            rec = {"case_id": case["case_id"], "index": case["index"],
                   "values": case["values"], "run": case["run"], "seed": case["seed"],
                   "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                   "summary": None, "wall_time_s": None}
        proto.write(json.dumps(rec) + "\n")
        proto.flush()
    proto.flush()
    os._exit(0)  # skip interpreter teardown (~0.2 s): nothing is left to flush


if __name__ == "__main__":
    sys.exit(main())
