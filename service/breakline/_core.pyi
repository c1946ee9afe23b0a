"""Type stubs for the compiled core (see breakline.triangulation for the meaning)."""

import numpy as np
import numpy.typing as npt

def triangulate(
    points: npt.NDArray[np.float64],
    z: npt.NDArray[np.float64] | None,
    segments: npt.NDArray[np.int32],
) -> dict[str, npt.NDArray[np.generic] | None]: ...
