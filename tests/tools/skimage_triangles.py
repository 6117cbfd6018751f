"""Triangle count of scikit-image's marching cubes on an exported .npy density volume.

Usage: skimage_triangles.py VOLUME.npy  -> prints the number of triangles (level 0).
"""
import sys

import numpy as np
from skimage import measure

volume = np.load(sys.argv[1])
_, faces, _, _ = measure.marching_cubes(volume, level=0.0)
print(len(faces))
