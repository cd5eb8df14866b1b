"""Image pre-processing steps of a study: enhancement (EN), channel (CH), pyramid (PYR).

The order is fixed by the design: enhance at full resolution → select the channel → downscale
(`preprocess` does all three). Every method follows the dtype contract in `dtypes`.

Pure image functions: this package imports nothing of the product but `doe.core` (errors, image
I/O, the registry it fills so that the study loader can validate EN and CH levels).
"""

from doe.core.registry import provide_methods

from . import methods as _methods  # noqa: F401  (importing registers every method)
from .channels import CHANNELS, select_channel
from .pipeline import preprocess
from .pyramid import downscale
from .registry import METHODS, Method, get_method, register

# the study loader (core layer) validates EN and CH levels through this registry
provide_methods(METHODS, CHANNELS)

from . import fusion  # noqa: E402  (registers the FUSION methods; needs the modules above)
from . import raw  # noqa: E402,F401  (registers the RAW developer)

__all__ = ["METHODS", "Method", "get_method", "register", "CHANNELS", "select_channel",
           "downscale", "preprocess"]
