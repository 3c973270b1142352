"""A robustness campaign: MPC against PID over sampled hydrodynamic model errors and sensor dropouts.

Run: ``python examples/robustness_campaign.py [OUT_DIR] [RUNS]`` (default ``out/robustness``, the
file's 64 runs), on two local worker processes. The campaign is ``examples/campaigns/robustness.toml``;
the same as ``htauv campaign examples/campaigns/robustness.toml --out OUT_DIR --workers 2``.

The executors start worker processes that import this script again, so the work sits under
``if __name__ == "__main__":``.
"""

import math
import sys
from pathlib import Path

from controller.campaign import load_campaign, run_campaign
from controller.campaign.report import outcomes

CAMPAIGN = Path(__file__).resolve().parent / "campaigns" / "robustness.toml"


def main() -> None:
    out = sys.argv[1] if len(sys.argv) > 1 else "out/robustness"
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else None
    spec = load_campaign(CAMPAIGN)
    print(f"{spec.name}: {spec.runs} runs of a {spec.sampling} plan x {', '.join(spec.controller_names)}")
    for q in spec.quantities:
        print(f"  {q.name} [{q.unit}]: {q.distribution.describe()}")
    result = run_campaign(spec, out, executor="processes", workers=2, runs=runs, progress=sys.stderr.isatty())
    rows = result.rows
    ended = outcomes(rows, spec.depth_tolerance)
    names = rows["controller"].to_pylist()
    rms = rows["pitch_rms"].to_pylist()
    for c in spec.controller_names:
        mine = [i for i, n in enumerate(names) if n == c]
        ok = sum(ended[i] == "success" for i in mine)
        worst = max((math.degrees(rms[i]) for i in mine if not math.isnan(rms[i])), default=math.nan)
        print(f"{c}: {ok}/{len(mine)} runs succeeded; worst pitch RMS error {worst:.2f} deg")
    print(f"report: {result.report}")


if __name__ == "__main__":
    main()
