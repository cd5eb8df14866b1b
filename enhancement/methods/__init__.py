"""One module per enhancement method; importing this package registers them all."""

from . import (  # noqa: F401
    ace,
    clahe,
    grayworld,
    greycard,
    hist,
    identity,  # noqa: F401
    pca,
    wallis,
)
