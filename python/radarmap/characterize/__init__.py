"""`radarmap characterize`: the thesis's sensor experiments (Burian 2014, 6.1–6.3)
re-created in simulated scenes. One module per experiment, each with
`run(settings, out_dir) -> dict` of its figures; `EXPERIMENTS` is the registry
in report order. See docs/characterize.md."""

from __future__ import annotations

from radarmap.characterize import beam, doppler, incidence, interference, materials, multipath, range_accuracy

EXPERIMENTS = {m.NAME: m.run for m in (beam, range_accuracy, materials, incidence, interference, multipath, doppler)}
