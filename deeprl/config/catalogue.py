"""The algorithms a command may name, as the config layer sees them: handed down by the layer above
it (the CLI reads ``deeprl.algos``' registry, ``deeprl.algos.catalogue()``: deeprl's registrations
and the installed packages' and registered classes), so that composing and validating a config
import no algorithm module and the layers point one way."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping


@dataclass(frozen=True)
class Catalogue:
    # algo= name -> its deeprl.config.algos.AlgorithmEntry: Config (the dataclass of its keys), check(cfg), actions,
    # family, pixel_network, own_loop, and load() for its class
    found: Mapping[str, Any]
    # algo= name -> why an installed package's entry point for it does not load
    broken: Mapping[str, str] = field(default_factory=dict)
