"""Synthetic underwater image sets with exact ground truth.

A submerged Roman room (mosaic floor, opus reticulatum walls, loose blocks, sand and algae) is
built from a seed as textured planar quads, rendered exactly, put under water (attenuation,
backscatter, forward scatter, marine snow, caustics) and saved as JPEGs with a COLMAP
ground-truth model. A source of image sets, above `doe.core` (which it fills the `synthetic`
set source of, see doe.core.registry) and below the runners. Public API:

- PRESETS: the seven sets of the reference study, by name (see presets.py for each one).
- TURBIDITY: water types clear, T1, T2, T2.5, T3, T3.5, T4 and their coefficients (Jerlov coastal
  types 1C, 3C, 5C, 6C, 7C, 8C, 9C).
- LAYOUTS: camera layouts aerial, oblique_wall, close_range, far_oblique.
- GENERATOR_VERSION: changes whenever the bytes for the same parameters change.
- validate_spec(spec) -> the full normalised parameter dict, or ValueError naming the key.
- generate_set(out_dir, *, preset, layout, images, size, turbidity, seed, **overrides) -> Path.
- Macro focus stacks (macro.py): MACRO_PRESETS, validate_macro_spec(spec),
  generate_macro_set(out_dir, *, preset, views, stack, size, fnumber, seed, **overrides) -> Path;
  scale_bar(set_dir) -> the `doe reconstruct --scale` text of a macro set, in millimetres.
"""

from doe.core.registry import SetSource, provide_set_source

from .generate import GENERATOR_VERSION, generate_set, is_complete, montage
from .presets import (
                             CAMERAS,
                             DEFAULTS,
                             LAYOUTS,
                             PRESETS,
                             TURBIDITY,
                             SpecError,
                             validate_spec,
)
from .macro import (MACRO_DEFAULTS, MACRO_GENERATOR_VERSION, MACRO_PRESETS, generate_macro_set,
                    validate_macro_spec)

from .macro_scale import scale_bar
from .sources import (generate_any, holds_stacks, holds_stereo, rendered_params, validate_any,
                      version_for)

# the study loader (core layer) validates and generates `synthetic:` sets through this registry:
# underwater sets, macro focus-stack sets for the macro_* presets, stereo tank sets for tank_*
provide_set_source(SetSource(kind="synthetic", version=GENERATOR_VERSION,
                             validate=validate_any, generate=generate_any,
                             version_for=version_for, holds_stacks=holds_stacks,
                             holds_stereo=holds_stereo, rendered_by=rendered_params))

__all__ = ["CAMERAS", "DEFAULTS", "GENERATOR_VERSION", "LAYOUTS", "PRESETS", "TURBIDITY",
           "SpecError", "generate_set", "is_complete", "montage", "validate_spec",
           "MACRO_DEFAULTS", "MACRO_GENERATOR_VERSION", "MACRO_PRESETS", "generate_macro_set",
           "validate_macro_spec", "scale_bar"]
