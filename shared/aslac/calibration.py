"""A calibration as integer parameters, computed on the host and applied by the step.

    cal = Calibration(values)      # values in FIELDS order (host.engines.params.calibration_for)

The step never needs the mount matrices themselves, only what they map into sensor axes:
  heading_t28[seg]   common-heading offset of each IMU's world frame (turn28; pelvis 0)
  shank_z_um/thigh_z_um  segment z axis (ankle->knee, knee->hip) in sensor axes, times the
                     segment length, um: r_world = R_ws @ this (eq. 5 chain vectors)
  hip_um             pelvis_to_hip_m (root -> hip, pelvis frame) in pelvis sensor axes, um
  pelvis_off_um      pelvis IMU position from the root (imu_offset_m) in sensor axes, um (eq. 1)
  g_um_s2            local gravity as the pelvis sensor sees it in the static start, um/s^2
  static_us          declared static start
  klen_thigh_q30 / klen_shank_q30  length 1-sigma / length / 1000 (Q30): eq. 6-7 length term
  hip_sigma_mm       1-sigma of each pelvis_to_hip component, mm
  hard_<seg>_c       magnetometer hard-iron offset, mag counts, subtracted before the heading
                     update (the float reference estimates it online; the board takes it from
                     the host's calibration, like a user's magnetometer calibration; the host
                     fits it over a raw recording with host.reference.magcal, as the float
                     reference's default mag_hard_iron does)
  <seg>_y_<a>_q14    the segment's y (flexion) axis in sensor axes, unit vector Q14: its world
                     heading is what the chain heading (settings.chain_heading) keeps parallel
  shank_ank_um       the shank IMU from the ankle (imu_offset_m + shank length along z) in
                     sensor axes, um: the lever arm of the ankle-still test (ankle.py)
"""
from shared.fx import SMALL_MAX

FIELDS = ("heading_pelvis_t28", "heading_thigh_t28", "heading_shank_t28",
          "thigh_z_x_um", "thigh_z_y_um", "thigh_z_z_um",
          "shank_z_x_um", "shank_z_y_um", "shank_z_z_um",
          "hip_x_um", "hip_y_um", "hip_z_um",
          "pelvis_off_x_um", "pelvis_off_y_um", "pelvis_off_z_um",
          "g_um_s2", "static_us", "klen_thigh_q30", "klen_shank_q30", "hip_sigma_mm",
          "hard_pelvis_x_c", "hard_pelvis_y_c", "hard_pelvis_z_c",
          "hard_thigh_x_c", "hard_thigh_y_c", "hard_thigh_z_c",
          "hard_shank_x_c", "hard_shank_y_c", "hard_shank_z_c",
          # appended: segment y axes in sensor axes (chain heading)
          "pelvis_y_x_q14", "pelvis_y_y_q14", "pelvis_y_z_q14",
          "thigh_y_x_q14", "thigh_y_y_q14", "thigh_y_z_q14",
          "shank_y_x_q14", "shank_y_y_q14", "shank_y_z_q14",
          # appended: the shank sensor from the ankle in sensor axes (ankle.py)
          "shank_ank_x_um", "shank_ank_y_um", "shank_ank_z_um")


class Calibration:
    """Integer calibration; vectors are also available as 3-lists (thigh_z_um, ...)."""

    def __init__(self, values):
        if len(values) != len(FIELDS):
            raise ValueError("Calibration: %d values given, %d fields" % (len(values), len(FIELDS)))
        for i in range(len(FIELDS)):
            v = values[i]
            if not isinstance(v, int) or v > SMALL_MAX or v < -SMALL_MAX:
                raise ValueError("Calibration.%s = %r is not an int inside +-(2^30-1)"
                                 % (FIELDS[i], v))
            setattr(self, FIELDS[i], v)
        for name in ("thigh_z", "shank_z", "hip", "pelvis_off", "shank_ank"):
            setattr(self, name + "_um", [getattr(self, name + "_" + a + "_um") for a in "xyz"])
        self.hard_c = [[getattr(self, "hard_%s_%s_c" % (seg, a)) for a in "xyz"]
                       for seg in ("pelvis", "thigh", "shank")]
        self.y_q14 = [[getattr(self, "%s_y_%s_q14" % (seg, a)) for a in "xyz"]
                      for seg in ("pelvis", "thigh", "shank")]
        self.heading_t28 = [self.heading_pelvis_t28, self.heading_thigh_t28,
                            self.heading_shank_t28]

    def values(self):
        return [getattr(self, f) for f in FIELDS]
