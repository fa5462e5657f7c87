"""Sensitivity of the seed paper's verdicts to the assumed parameters: each assumed parameter
(group) of the presets scaled by 1 -+ SENSITIVITY_BAND on the gliders it applies to."""

from __future__ import annotations

from typing import Any

import numpy as np

from glider_casadi.dynamics import GliderModel
from glider_casadi.errors import GliderError
from glider_casadi.parameters import with_changes
from glider_casadi.vehicle import Vehicle
from studies.paper_claims import SENSITIVITY, SENSITIVITY_BAND, PairMetrics, claim_verdicts, pair_metrics


def sensitivity(
    models: dict[str, GliderModel],
    vehicles: dict[str, Vehicle],
    base: PairMetrics,
    base_verdicts: dict[str, tuple[str, str]],
    quick: bool,
) -> list[dict[str, Any]]:
    """Re-evaluate each verdict with one assumed parameter (group) scaled by 1 -+ 30 % (quick:
    the first two groups); ``base``: the metrics of the presets (the rectangular glider's are
    reused where a group leaves it unchanged)."""
    rows = []
    groups = list(SENSITIVITY.items())[:2] if quick else list(SENSITIVITY.items())
    for label, (names, gliders) in groups:
        for factor in (1 - SENSITIVITY_BAND, 1 + SENSITIVITY_BAND):
            params = {}
            for k, vehicle in vehicles.items():
                base_p = models[k].p
                changes = {n: base_p[models[k].param_index(n)] * factor for n in names if k in gliders}
                params[k] = models[k].parameters_of(with_changes(vehicle, **changes))
            same = np.array_equal(params["rectangular"], base.own["rectangular"].p)
            try:
                metrics = pair_metrics(models, params, base.gliders["rectangular"] if same else None)
                values = metrics.claim_values()
                verdicts = claim_verdicts(values)
                flips = [key for key in verdicts if verdicts[key][0] != base_verdicts[key][0]]
                rows.append(
                    {
                        "parameter": label,
                        "factor": factor,
                        "flipped": flips,
                        "values": values,
                        "verdicts": {k: v[0] for k, v in verdicts.items()},
                    }
                )
            except GliderError as exc:
                rows.append({"parameter": label, "factor": factor, "flipped": ["(trim failed)"], "error": str(exc)})
    return rows
