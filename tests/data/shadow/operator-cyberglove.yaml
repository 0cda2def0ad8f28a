# A Shadow-format cyberglove calibration written for glovemap's tests (the
# shape of sr_cyberglove_config's calibrations/*.yaml: per sensor,
# [normalised raw, degrees] points; the values are this file's own). The
# index DIJ is a placeholder, as in files for gloves without the sensor;
# the wrist pitch has three points.
{'cyberglove_calibration': [
['G_ThumbRotate', [[0.050000,-55.000000],[0.310000,58.000000]]],
['G_ThumbMPJ', [[0.420000,-28.000000],[0.505000,31.000000]]],
['G_ThumbIJ', [[0.410000,0.000000],[0.610000,85.000000]]],
['G_ThumbAb', [[0.170000,0.000000],[0.560000,48.000000]]],
['G_IndexMPJ', [[0.290000,0.000000],[0.600000,88.000000]]],
['G_IndexPIJ', [[0.120000,0.000000],[0.640000,92.000000]]],
['G_IndexDIJ', [[-0.001000,0.000000],[0.000000,90.000000]]],
['G_MiddleIndexAb', [[0.430000,45.000000],[0.610000,0.000000]]],
['G_MiddleMPJ', [[0.260000,0.000000],[0.560000,90.000000]]],
['G_WristPitch', [[0.260000,-30.000000],[0.480000,0.000000],[0.710000,42.000000]]],
]}
