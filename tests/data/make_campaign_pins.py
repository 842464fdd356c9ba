"""Write ``campaign_pins.json``: a few campaign rows of every irregularity kind, as computed
by the campaign code at the time the pins were made (commit 4fbe1be, before the campaign layer
was rebuilt as a package). ``tests/regression/test_campaign_pins.py`` asserts that today's
code gives the same rows bit for bit.

Re-pinned once, on 2026-12-20, for issue 19's default static-force convention ('contact': the
contact force at rest is the static force). Before re-pinning, the same campaigns run with
``static_force_convention = "unstretched"`` gave the old pins bit for bit (installation and
wear checked), so that convention was the only change.

Re-pinned a second time, on 2026-12-20, for issue 18 item 3's kernel (the mass product by
stencils, one factor array for both sweeps: the same sums in another order). Before
re-pinning, today's code with the earlier storage (``linear_operator(...,
single_factor=False, stencil_mass=False)``) gave the pins bit for bit; the new kernel moves
them by at most 1.5e-11 relative.

Run only to re-pin deliberately (a change of the physics), never to make the test pass:
``python tests/data/make_campaign_pins.py``.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

import pyarrow.parquet as pq

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

from campaign_pin_cases import CAMPAIGNS, CASE, PINNED_KEYS  # noqa: E402


def main() -> None:
    try:  # the layout at the time the pins were made
        from pantocat.campaign import load_campaign, run_campaign
    except ImportError:
        from pantocat.campaign.runner import run_campaign  # type: ignore[no-redef]

        from pantocat.campaign.spec import load_campaign  # type: ignore[no-redef]
    pins: dict[str, list[dict[str, object]]] = {}
    for kind, text in CAMPAIGNS.items():
        with tempfile.TemporaryDirectory() as tmp:
            base = Path(tmp)
            (base / "case.toml").write_text(CASE, encoding="utf-8")
            (base / "campaign.toml").write_text(text, encoding="utf-8")
            campaign, case = load_campaign(base / "campaign.toml")
            run_campaign(campaign, case, base / "out", workers=1)
            rows = pq.read_table(base / "out" / "statistics.parquet").to_pylist()
        rows.sort(key=lambda r: (r["design_point"], r["sample"]))
        pins[kind] = [{k: r[k] for k in ("design_point", "sample", *PINNED_KEYS) if k in r}
                      for r in rows]
        print(kind, [(r["sample"], r["std_N"]) for r in pins[kind]])
    (HERE / "campaign_pins.json").write_text(json.dumps(pins, indent=1) + "\n",
                                             encoding="utf-8")


if __name__ == "__main__":
    main()
