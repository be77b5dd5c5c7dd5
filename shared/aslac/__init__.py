"""The fixed-point A-SLAC filter that runs on the board (issue 5), one concept per module.

    from shared.aslac.step import Aslac
    a = Aslac(settings, calibration)   # integer parameters computed on the host
    a.step(raw, t_us)                  # raw: the `raw` packet's values, exactly as the drivers give them
    uart.write(a.frame)                # the `state` packet (shared.protocol encoder)

settings.py     integer settings and per-step gains (Settings, Gains, lp_gain_q30)
calibration.py  integer calibration applied by the step (mount vectors, headings, lengths, gravity)
config_layout.py  LAYOUT_HASH: which Settings / Calibration value sits at which config key
orientation.py  per-IMU orientation filter (port of host/reference/orientation_filter.py)
heading.py      its magnetometer heading update (norm and dip rejection, reference relearning)
contact.py      foot contact from the four FSRs (port of host/reference/contact.py)
kinematics.py   eq. 1 root acceleration, eq. 5 kinematic root velocity, eq. 6-7 variance
velocity.py     eq. 2, 4, 8-13 velocity filter (paper window mode)
stride.py       eq. 14-17 stride-vector position with the even-ground constraint
step.py         the Aslac object: one call per sample, no allocation, no floats
Q formats and ranges: docs/fixed-point.md.
"""
