"""The dashboard's only door to tlac_core: parameters, stored runs, analysis results, jobs' work.

Everything the app shows comes out of a tlac_core function called here; nothing else in app/
imports tlac_core (app.cli only for the command's error type and entry point; the figure
builders take tlac_core result objects). :mod:`app.services.params` is the parameter set of the
control panel; :mod:`app.services.data` the :class:`Services` over one store and case set, which
memoises what is expensive (:mod:`app.services.memo`);
:mod:`app.services.imported` the imported sets (other tools' runs), read-only.
"""

from app.services.data import (
    DEFAULT_THRESHOLD_MODE,
    EXCEEDANCE_PROBABILITIES,
    THRESHOLD_MODES,
    BaselineMissing,
    ClosedLoop,
    EnergyView,
    ExceedanceView,
    Preview,
    Services,
)
from app.services.imported import SIMULATED, ImportedSet
from app.services.params import (
    PANEL_ORDER,
    ParamCheck,
    ParamField,
    check_params,
    decode_upload,
    default_values,
    param_fields,
    params_digest,
    params_from_toml,
    params_key,
    params_toml,
    preset_name,
    preset_names,
    preset_values,
    values_of,
)
from tlac_core.schema import ConfigError
from tlac_core.store import StoreError

__all__ = ["Services", "ParamField", "ParamCheck", "Preview", "ClosedLoop", "ExceedanceView", "EnergyView",
           "BaselineMissing", "ConfigError", "StoreError", "param_fields", "check_params", "default_values",
           "values_of", "params_digest", "params_key", "params_toml", "params_from_toml", "decode_upload",
           "EXCEEDANCE_PROBABILITIES", "PANEL_ORDER", "preset_names", "preset_values", "preset_name",
           "THRESHOLD_MODES", "DEFAULT_THRESHOLD_MODE", "SIMULATED", "ImportedSet"]
