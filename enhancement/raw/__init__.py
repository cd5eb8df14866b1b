"""RAW levels: camera RAW files developed before EN → CH → PYR (LibRaw, through rawpy).

`develop(path, params, gains)` gives the developed RGB image, `sensor_green(path, params)` the
half-resolution sensor channel G_raw, `raw_card_gains(reference, params)` a grey card's gains.
Importing this package registers the developer, so the study loader can check RAW levels.
"""

from doe.core.registry import provide_raw_developer

from .develop import develop, raw_card_gains
from .params import DEVELOPER
from .sensor import sensor_green

provide_raw_developer(DEVELOPER)

__all__ = ["DEVELOPER", "develop", "raw_card_gains", "sensor_green"]
