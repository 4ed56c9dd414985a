"""Multiblade (Coleman) analysis of Hammond's ground resonance model (docs/ground_resonance.md).

Every number comes from the core's model (``rotortrim.models.ground_resonance``, or the
``model=`` given where a function takes one): its parameter table, right-hand side, step rule and
Floquet analysis. The package holds

* :mod:`.transform`: the multiblade transformation of blade coordinates and of the whole state
  (:func:`to_multiblade`, :func:`from_multiblade`, :func:`mbc_basis`, :func:`state_transformation`,
  :func:`model_to_mbc`, :func:`mbc_to_model`);
* :mod:`.analysis`: the constant-coefficient fixed-frame model (:func:`multiblade_model`), the
  periodic model's A(t), B(t) and monodromy from the core (:func:`first_order_matrices`,
  :func:`monodromy`, :func:`spectral_radius`), Deutsch's criterion (:func:`deutsch_criterion`) and
  the instability band over the rotor speed (:func:`instability_band`);
* :mod:`.modes`: mode participation, labels and Floquet exponents (:func:`label_modes`, ...);
* :mod:`.report`: the Floquet report that ``rotortrim floquet`` prints for this model
  (:func:`floquet_report`, :func:`format_floquet_report`).

:data:`DEFAULTS` is the core model's parameter table at its defaults (SI units).
"""

from __future__ import annotations

from .analysis import (
    MultibladeModel,
    default_steps_per_period,
    deutsch_criterion,
    first_order_matrices,
    instability_band,
    monodromy,
    multiblade_model,
    spectral_radius,
)
from .modes import floquet_exponents, label_model_modes, label_modes, mode_participation
from .report import floquet_report, format_floquet_report
from .transform import (
    azimuths,
    from_multiblade,
    mbc_basis,
    mbc_names,
    mbc_to_model,
    model_to_mbc,
    resolve,
    state_transformation,
    to_multiblade,
)

#: The parameters of the core's ground resonance model at their defaults (docs/models.md §2), SI;
#: ``N`` and ``inoperative`` as int.
DEFAULTS: dict[str, float] = resolve({})

__all__ = [
    "DEFAULTS",
    "MultibladeModel",
    "azimuths",
    "default_steps_per_period",
    "deutsch_criterion",
    "first_order_matrices",
    "floquet_exponents",
    "floquet_report",
    "format_floquet_report",
    "from_multiblade",
    "instability_band",
    "label_model_modes",
    "label_modes",
    "mbc_basis",
    "mbc_names",
    "mbc_to_model",
    "mode_participation",
    "model_to_mbc",
    "monodromy",
    "multiblade_model",
    "resolve",
    "spectral_radius",
    "state_transformation",
    "to_multiblade",
]
