"""Wind: IEC turbulence formulas, the Mann box generator and its cache, the batched inflow
field and the 'actual' rotor-averaged wind (DESIGN.md 4.1).

Imports only numpy, scipy, the standard library and tlac_core.schema/config/paths.
"""

from tlac_core.wind.boxes import box_path, case_boxes, case_seed, iter_unit_boxes, unit_box, unit_boxes
from tlac_core.wind.field import WindField
from tlac_core.wind.iec import (
    average_wind_speed,
    case_sigma,
    etm_sigma,
    mann_length_scale,
    ntm_sigma,
    profile_factor,
    reference_intensity,
    reference_wind_speed,
    sigma_1,
    turbulence_scale_parameter,
    wind_profile,
)
from tlac_core.wind.mann import GENERATOR_VERSION, MannTensor, generate_box, length_scale_for, spectral_tensor
from tlac_core.wind.rotor_average import (
    LinearShear,
    RotorAverage,
    disk_mask,
    fit_linear_shear,
    linear_shear_weights,
    rotor_average,
    summarize,
)

__all__ = [
    "GENERATOR_VERSION",
    "LinearShear",
    "MannTensor",
    "RotorAverage",
    "WindField",
    "average_wind_speed",
    "box_path",
    "case_boxes",
    "case_seed",
    "case_sigma",
    "disk_mask",
    "etm_sigma",
    "fit_linear_shear",
    "generate_box",
    "iter_unit_boxes",
    "length_scale_for",
    "linear_shear_weights",
    "mann_length_scale",
    "ntm_sigma",
    "profile_factor",
    "reference_intensity",
    "reference_wind_speed",
    "rotor_average",
    "sigma_1",
    "spectral_tensor",
    "summarize",
    "turbulence_scale_parameter",
    "unit_box",
    "unit_boxes",
    "wind_profile",
]
