"""The one table of the wire protocol: every packet type, field, scale, unit and code.

Encoder, decoder, schema hash and docs/protocol.md are all derived from these tuples
(shared.protocol.layout); nothing else declares a field. MAVLink rules: a released field
is never moved, renamed or rescaled; new fields are appended at the end of a packet and
new packet types take new ids. Any change here changes SCHEMA_HASH, which travels in
`hello`, `status` and `command`, so a firmware/host mismatch is reported, not mis-decoded.

Field tuple: (name, code, scale, unit, description)
  code   struct code, little-endian: b B h H i I; "3h" is a vector stored as name_x,
         name_y, name_z (three int16).
  scale  decimal string: SI value = raw * scale. A string (not a float) so the schema
         hash is identical on CPython and on single-precision MicroPython ports.
         "1" means the raw integer is the value (counts, bits, codes).
  unit   SI unit of raw*scale ("m/s^2", "rad/s", "T", "m/s", "m", "V", "s", "1"),
         "count", or "bits NAME" / "enum NAME" naming a table in ENUM_TABLE.
The first field of `hello`, `status` and `command` is `schema_hash` and stays first for
ever, so a peer with another table can still read it.

Raw counts are at the full scales the firmware must configure (datasheet sensitivities):
  LSM6DSOX accelerometer +-16 g: 0.488 mg/LSB -> 0.488e-3 * 9.80665 m/s^2 per LSB
  LSM6DSOX gyroscope +-2000 dps: 70 mdps/LSB  -> 0.070 * pi / 180 rad/s per LSB
  LIS3MDL magnetometer +-4 gauss: 6842 LSB/gauss -> 1e-4 / 6842 T per LSB
"""

PROTOCOL_NAME = "aslac-wire"
PROTOCOL_VERSION = 1

# Scales (strings, see above), computed to 11 significant digits.
ACC_SCALE = "0.0047856452"        # m/s^2 per LSB (0.488 mg/LSB at +-16 g)
GYRO_SCALE = "0.0012217304764"    # rad/s per LSB (70 mdps/LSB at +-2000 dps)
MAG_SCALE = "1.4615609471e-8"     # T per LSB (1/6842 gauss/LSB at +-4 gauss)

# (type_id, name, sender, description, fields)
PACKET_TABLE = (
    (0x01, "hello", "device", "Sent at boot (seq 0) and on request: who is talking, with which table.", (
        ("schema_hash", "H", "1", "count", "CRC-16 of this table (layout.SCHEMA_HASH); always first"),
        ("proto_version", "B", "1", "count", "PROTOCOL_VERSION of the sender"),
        ("fw_major", "B", "1", "count", "firmware version, major"),
        ("fw_minor", "B", "1", "count", "firmware version, minor"),
        ("fw_patch", "B", "1", "count", "firmware version, patch"),
        ("device_id", "I", "1", "count", "low 32 bits of the board's unique id"),
        ("sample_rate_hz", "H", "1", "count", "sensor sample rate (Hz), 50..200"),
        ("state_rate_hz", "B", "1", "count", "state packet rate (Hz)"),
        ("ts_wrap_bits", "B", "1", "count", "device timestamp wraps at 2**ts_wrap_bits us (30 on MicroPython)"),
    )),
    (0x02, "raw", "device", "One synchronised sample of the three IMUs and the four FSRs, in sensor counts.", (
        ("pelvis_acc", "3h", ACC_SCALE, "m/s^2", "pelvis specific force, sensor axes"),
        ("pelvis_gyro", "3h", GYRO_SCALE, "rad/s", "pelvis angular rate, sensor axes"),
        ("pelvis_mag", "3h", MAG_SCALE, "T", "pelvis magnetic field, sensor axes"),
        ("thigh_acc", "3h", ACC_SCALE, "m/s^2", "right thigh specific force"),
        ("thigh_gyro", "3h", GYRO_SCALE, "rad/s", "right thigh angular rate"),
        ("thigh_mag", "3h", MAG_SCALE, "T", "right thigh magnetic field"),
        ("shank_acc", "3h", ACC_SCALE, "m/s^2", "right shank specific force"),
        ("shank_gyro", "3h", GYRO_SCALE, "rad/s", "right shank angular rate"),
        ("shank_mag", "3h", MAG_SCALE, "T", "right shank magnetic field"),
        ("fsr_heel", "H", "1", "count", "heel FSR, ADC counts (0..65535 full scale)"),
        ("fsr_lat_mid", "H", "1", "count", "lateral midfoot FSR, ADC counts"),
        ("fsr_met1", "H", "1", "count", "first metatarsal head FSR, ADC counts"),
        ("fsr_hallux", "H", "1", "count", "hallux FSR, ADC counts"),
        ("fresh", "B", "1", "bits HEALTH", "which sensors delivered a new reading for this sample (HEALTH bits 0-6)"),
    )),
    (0x03, "state", "device", "The filter's estimate; 50 Hz. Exactly 32 bytes on the wire: no room to append.", (
        ("root_vel", "3h", "0.001", "m/s", "root (pelvis) velocity, navigation frame, mm/s"),
        ("pos_x", "i", "0.001", "m", "root position x (north/forward), mm"),
        ("pos_y", "i", "0.001", "m", "root position y, mm"),
        ("pos_z", "h", "0.001", "m", "root position z (up), mm, saturates at +-32.767 m"),
        ("vel_sigma", "B", "0.004", "m/s", "1-sigma of the root velocity, 4 mm/s per LSB, saturates at 255"),
        ("contact", "B", "1", "bits CONTACT", "foot contact and which FSRs are loaded"),
        ("quality", "B", "1", "bits QUALITY", "what the estimate is based on"),
        ("steps", "H", "1", "count", "right-foot steps since start, wraps at 65536"),
    )),
    (0x04, "status", "device", "Health of the device; 1 Hz. Counters wrap at 65536.", (
        ("schema_hash", "H", "1", "count", "CRC-16 of this table; always first"),
        ("battery_mv", "H", "0.001", "V", "battery voltage, mV"),
        ("sensor_health", "H", "1", "bits HEALTH", "sensors present and answering"),
        ("i2c_errors", "H", "1", "count", "I2C transactions that failed (NACK, timeout, stuck bus)"),
        ("fifo_overruns", "H", "1", "count", "IMU FIFO overruns"),
        ("samples_dropped", "H", "1", "count", "sample instants with no complete sample"),
        ("rx_frames_bad", "H", "1", "count", "received frames that failed COBS/CRC/length/type checks"),
        ("cmds_rejected", "H", "1", "count", "commands answered with nack"),
        ("loop_load", "H", "0.001", "1", "fraction of the sample period spent working, per mille"),
        ("config_fallback", "B", "1", "count", "1 when config.json was missing or corrupt and defaults are in use"),
        ("reset_cause", "B", "1", "enum RESET", "why the board last started"),
        ("uptime_s", "I", "1", "s", "seconds since boot"),
        ("heap_free", "I", "1", "count", "free heap bytes (gc.mem_free())"),
    )),
    (0x05, "event", "device", "Something happened at t_us (contact on/off, heel strike, calibration...).", (
        ("code", "B", "1", "enum EVENT", "what happened"),
        ("source", "B", "1", "count", "which sensor/FSR (HEALTH bit number) or 0"),
        ("value", "i", "1", "count", "event-specific (step count, calibration result, ...)"),
    )),
    (0x10, "command", "host", "Host -> device request; answered by ack or nack with this frame's seq.", (
        ("schema_hash", "H", "1", "count", "CRC-16 of the host's table; always first"),
        ("op", "B", "1", "enum OP", "what to do (OP_TABLE gives the arguments and their bounds)"),
        ("token", "I", "1", "count", "pairing token (required over TCP; 0 over USB)"),
        ("arg0", "i", "1", "count", "first argument, meaning per OP_TABLE"),
        ("arg1", "i", "1", "count", "second argument"),
        ("arg2", "i", "1", "count", "third argument"),
        ("arg3", "i", "1", "count", "fourth argument"),
    )),
    (0x11, "ack", "device", "A command was accepted.", (
        ("cmd_seq", "H", "1", "count", "seq of the command frame"),
        ("op", "B", "1", "enum OP", "op of the command"),
        ("result", "i", "1", "count", "op-specific result (e.g. the value read by config_get)"),
    )),
    (0x12, "nack", "device", "A command was refused; nothing was done.", (
        ("cmd_seq", "H", "1", "count", "seq of the command frame"),
        ("op", "B", "1", "enum OP", "op of the command (0 if unreadable)"),
        ("reason", "B", "1", "enum NACK", "why"),
    )),
)

# (name, kind, ((member, value, description), ...)); kind "bits" = bit masks, "enum" = codes.
ENUM_TABLE = (
    ("CONTACT", "bits", (
        ("foot", 0x01, "the filter treats the right foot as on the ground"),
        ("heel", 0x02, "heel FSR above threshold"),
        ("lat_mid", 0x04, "lateral midfoot FSR above threshold"),
        ("met1", 0x08, "first metatarsal FSR above threshold"),
        ("hallux", 0x10, "hallux FSR above threshold"),
    )),
    ("QUALITY", "bits", (
        ("calibrated", 0x01, "static and walking calibration are valid"),
        ("zupt", 0x02, "a zero-velocity (stance) update was applied since the last state"),
        ("kinematic", 0x04, "the leg-kinematics velocity update was applied since the last state"),
        ("mag_heading", 0x08, "heading is corrected by the magnetometers"),
        ("degraded", 0x10, "a sensor is missing; the estimate runs on fewer inputs"),
        ("saturated", 0x20, "a sensor reading saturated since the last state"),
        ("airborne", 0x40, "flight phase (jump or running float)"),
        ("initialising", 0x80, "filter still converging after start or reset"),
    )),
    ("HEALTH", "bits", (
        ("pelvis_imu", 0x0001, "pelvis LSM6DSOX"),
        ("pelvis_mag", 0x0002, "pelvis LIS3MDL"),
        ("thigh_imu", 0x0004, "thigh LSM6DSOX"),
        ("thigh_mag", 0x0008, "thigh LIS3MDL"),
        ("shank_imu", 0x0010, "shank LSM6DSOX"),
        ("shank_mag", 0x0020, "shank LIS3MDL"),
        ("fsr_adc", 0x0040, "FSR ADC (ADS1115 or on-chip)"),
        ("fsr_heel", 0x0080, "heel FSR reads plausibly (not open, not shorted)"),
        ("fsr_lat_mid", 0x0100, "lateral midfoot FSR reads plausibly"),
        ("fsr_met1", 0x0200, "first metatarsal FSR reads plausibly"),
        ("fsr_hallux", 0x0400, "hallux FSR reads plausibly"),
        ("battery", 0x0800, "battery voltage measurable and above cut-off"),
    )),
    ("EVENT", "enum", (
        ("boot", 1, "firmware started; value = reset cause"),
        ("contact_on", 2, "right foot contact began"),
        ("contact_off", 3, "right foot contact ended"),
        ("heel_strike", 4, "heel strike; value = step count"),
        ("toe_off", 5, "toe off; value = step count"),
        ("calibration_done", 6, "calibration finished; value = phase (1 static, 2 walking)"),
        ("calibration_failed", 7, "calibration failed; value = NACK reason"),
        ("sensor_lost", 8, "a sensor stopped answering; source = HEALTH bit number"),
        ("sensor_back", 9, "a lost sensor answers again; source = HEALTH bit number"),
        ("config_fallback", 10, "config missing or corrupt, defaults in use; value 1: only the filter values were dropped (laid out by another firmware)"),
        ("takeoff", 11, "both feet left the ground (jump)"),
        ("landing", 12, "landing after a flight phase; value = flight time in ms"),
        ("loop_overrun", 13, "a sample period overran; value = overrun in us"),
        ("started", 14, "estimation started"),
        ("stopped", 15, "estimation stopped"),
    )),
    ("NACK", "enum", (
        ("unknown_op", 1, "op is not in OP_TABLE"),
        ("bad_arg", 2, "an argument is out of its bounds (unused arguments must be 0)"),
        ("bad_length", 3, "the command frame has the wrong length"),
        ("not_paired", 4, "token missing or wrong (TCP link)"),
        ("schema", 5, "the command's schema_hash differs from the device's"),
        ("busy", 6, "another operation (e.g. calibration) is running"),
        ("bad_state", 7, "not possible in the current state (e.g. calibrate while stopped)"),
        ("storage", 8, "writing the config to flash failed"),
        ("unsupported", 9, "this board or build cannot do that"),
    )),
    ("RESET", "enum", (
        ("power_on", 1, "power-on or brown-out"),
        ("watchdog", 2, "watchdog timeout"),
        ("soft", 3, "soft reset (reboot command, Ctrl-D)"),
        ("hard", 4, "reset button or debugger"),
        ("other", 5, "anything else"),
    )),
)

# Commands: (op, name, ((arg, lo, hi, unit), ...), description). Unlisted args must be 0.
# Bounds stay inside the small-int range so the firmware checks them without big ints.
OP_TABLE = (
    (1, "start", (), "start estimation (resets position and step count)"),
    (2, "stop", (), "stop estimation; sampling continues"),
    (3, "raw_on", (), "stream raw packets at the sample rate"),
    (4, "raw_off", (), "stop raw packets"),
    (5, "calibrate_static", (("seconds", 1, 10, "s"),), "stand still: gyro biases and mount tilt"),
    (6, "calibrate_walk", (("steps", 4, 40, "count"),), "walk straight: mount heading, contact thresholds"),
    (7, "set_body", (("thigh_mm", 150, 800, "mm"), ("shank_mm", 150, 800, "mm"),
                     ("ankle_height_mm", 20, 200, "mm"), ("hip_offset_mm", 0, 400, "mm")),
     "segment lengths of the wearer"),
    (8, "set_mount", (("sensor", 0, 2, "0 pelvis, 1 thigh, 2 shank"), ("roll_mrad", -3142, 3142, "mrad"),
                      ("pitch_mrad", -3142, 3142, "mrad"), ("yaw_mrad", -3142, 3142, "mrad")),
     "mount rotation of one IMU, sensor to segment"),
    (9, "config_get", (("key", 0, 255, "config key id"),), "ack.result = value of a config key"),
    (10, "config_set", (("key", 0, 255, "config key id"), ("value", -1073741823, 1073741823, "count")),
     "set a config key (RAM until config_save)"),
    (11, "config_save", (), "write the config to flash"),
    (12, "config_reset", (), "restore defaults (RAM until config_save)"),
    (13, "set_rate", (("sample_hz", 50, 200, "Hz"), ("state_hz", 1, 100, "Hz")), "sample and state rates"),
    (14, "set_token", (("token_hi", 0, 65535, "count"), ("token_lo", 0, 65535, "count")),
     "pairing token for TCP = hi*65536 + lo; accepted over USB only"),
    (15, "wifi", (("enable", 0, 1, "count"),), "enable or disable the TCP server"),
    (16, "hello", (), "send a hello packet now"),
    (17, "ping", (("nonce", 0, 65535, "count"),), "ack.result = nonce"),
    (18, "reboot", (), "reset the board after the ack is sent"),
)

# config_get / config_set key ids of the filter's integer values (firmware/config.py holds them,
# host.monitor_fetch reads them): shared.aslac Settings values in FIELDS order from this key
# (room for 110), Calibration values from the next (room for 46, up to key 255)
CONFIG_KEY_SETTINGS0 = 100
CONFIG_KEY_CALIBRATION0 = 210
# read-only: the CRC-16 of which Settings and Calibration value sits at which key
# (shared.aslac.config_layout.LAYOUT_HASH), so a host never reads or writes the filter values
# of a firmware whose FIELDS differ from its own (0 on a build without the filter)
CONFIG_KEY_FILTER_LAYOUT = 9
