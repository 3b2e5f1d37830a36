"""Hook loads: the static hook load along the well, trip loads, calibration of friction
against measured trips, and the buckling limits the wall contact is checked against."""
