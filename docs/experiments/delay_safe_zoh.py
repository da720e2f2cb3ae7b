"""Whether the delay-safe loop can take the sampled-exact trajectory (docs/agents.md, "The
searched compensator `search-la-dd`"), on training draws only.

    python docs/experiments/delay_safe_zoh.py

The delayed plants of the reduced `duty` and `robust` suites of the training seeds 1100-1105
(those of docs/experiments/delay_safe_feed_forward.py) under P-PI-FFFO with the shipped
`search-la-dd`'s delay-safe gains (kp 0.0069, P 75.3, residual filter 19 ms): alone, and with
the 2-DOF trajectory and feed-forward, default or sampled-exact, at shares 0.15, 0.3 and 0.5 ×
landings of 0, 3 and 8 µm: settled, median / p90 [ms], rule breaks, median / p90 / max overshoot
[µm]. About twenty seconds.
"""

from __future__ import annotations

import itertools

from delay_safe_feed_forward import cell, start

from presliding_env.control import two_dof_accel

SAFE = {"kp": 0.0069, "p": 75.3, "residual_filter_s": 0.019}
LANDINGS = ((0.0, 0.01), (0.003, 0.006), (0.008, 0.01))  # offset [mm], time constant [s]


def main() -> None:
    delayed = start(__doc__, ("loop",))

    def line(label: str, spec: dict) -> None:
        print(f"| {label} | " + " | ".join(cell(spec, scs) for scs in delayed.values()) + " |", flush=True)

    line("FFFO alone", {"controller": "p-pi-fffo", **SAFE})
    for zoh, share, (offset, tau) in itertools.product((False, True), (0.15, 0.3, 0.5), LANDINGS):
        spec = {"controller": "p-pi-fffo-2dof", **SAFE, "trajectory_accel_mm_s2": two_dof_accel(share=share),
                "landing_offset_mm": offset, "landing_tau_s": tau, "trajectory_zoh": zoh}  # fmt: skip
        line(f"{'sampled-exact' if zoh else 'default'}, share {share}, landing {offset * 1e3:g} µm", spec)


if __name__ == "__main__":
    main()
