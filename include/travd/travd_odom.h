/* travd odometry input: the datagram layout a robot base sends its pose in.
 *
 * Purpose: travd needs the camera's pose to place each depth frame in its
 * map. A robot base that knows its own pose (wheel odometry, a localiser)
 * sends it to travd as one small UDP datagram per measurement. This header is
 * the wire contract, written in C so base firmware can include it unchanged;
 * travd's encoder and decoder (src/pose/odometry_datagram.hpp) are checked
 * against it.
 *
 * Contract:
 * - One datagram = one pose measurement, exactly header_size bytes of UDP
 *   payload (TRAVD_ODOM_DATAGRAM_BYTES for version 1). Send each measurement
 *   as it is taken (typically 20..200 Hz); travd interpolates between them to
 *   its depth frames' capture times, so do not resample on the sender.
 * - Every multi-byte field is LITTLE-ENDIAN on the wire; float64 is IEEE-754
 *   binary64. On a little-endian host the struct below overlays the bytes
 *   exactly (every field naturally aligned, no implicit padding; the static
 *   asserts prove it). A big-endian sender must store the bytes itself.
 * - crc32 is CRC-32/IEEE 802.3 (reflected polynomial 0xEDB88320, initial value
 *   0xFFFFFFFF, final XOR 0xFFFFFFFF; "123456789" gives 0xCBF43926) over all
 *   header_size bytes with the crc32 field set to zero.
 * - A receiver accepts version == TRAVD_ODOM_VERSION and any header_size >=
 *   TRAVD_ODOM_DATAGRAM_BYTES that equals the datagram's length, so fields
 *   may be appended later without breaking old receivers. It rejects (and
 *   counts) anything else, unknown flag bits, non-finite values, quaternions
 *   whose norm is not within TRAVD_ODOM_QUATERNION_NORM_TOLERANCE of 1, and
 *   timestamps that are not strictly newer than the previous accepted one.
 * - timestamp_ns is when the pose was MEASURED (not when it was sent), on
 *   CLOCK_MONOTONIC of the travd host. A sender on another machine cannot
 *   read that clock: it sets TRAVD_ODOM_FLAG_REALTIME and stamps with
 *   CLOCK_REALTIME, and both machines must be NTP/PTP synchronised (travd
 *   converts with the offset between its two clocks at receipt).
 *
 * Frames: the odometry frame is the base's fixed world (x, y horizontal, z up,
 * metres); the base frame is x forward, y left, z up. The quaternion rotates
 * base-frame vectors into the odometry frame. travd uses only the position
 * and the heading (yaw) of the base: the camera's tilt comes from gravity,
 * which wheel odometry cannot observe.
 *
 * Datagram, byte by byte (offset, size, type, field):
 *    0  4  u32  magic          TRAVD_ODOM_MAGIC (bytes 'T' 'V' 'O' 'D')
 *    4  2  u16  version        TRAVD_ODOM_VERSION
 *    6  2  u16  header_size    bytes in the datagram (>= 88)
 *    8  4  u32  sequence       +1 per datagram sent (wraps); gaps = losses
 *   12  4  u32  flags          bit 0 TRAVD_ODOM_FLAG_REALTIME; others zero
 *   16  8  u64  timestamp_ns   measurement time, see above (> 0)
 *   24  8  f64  position_x_m   base origin in the odometry frame
 *   32  8  f64  position_y_m
 *   40  8  f64  position_z_m
 *   48  8  f64  orientation_w  unit quaternion, base -> odometry frame
 *   56  8  f64  orientation_x
 *   64  8  f64  orientation_y
 *   72  8  f64  orientation_z
 *   80  4  u32  crc32          see above
 *   84  4  u32  reserved       sent as zero, ignored by receivers (keeps the
 *                              size a multiple of 8 for arrays of records)
 *   88                         (end of the version-1 datagram)
 */
#ifndef TRAVD_ODOM_H
#define TRAVD_ODOM_H

#include <stddef.h>
#include <stdint.h>

#define TRAVD_ODOM_MAGIC 0x444F5654u /* "TVOD" as little-endian bytes */
#define TRAVD_ODOM_VERSION 1u
#define TRAVD_ODOM_DATAGRAM_BYTES 88u
#define TRAVD_ODOM_CRC32_OFFSET 80u
#define TRAVD_ODOM_FLAG_REALTIME 0x1u /* timestamp_ns is CLOCK_REALTIME, not CLOCK_MONOTONIC */
#define TRAVD_ODOM_KNOWN_FLAGS TRAVD_ODOM_FLAG_REALTIME
#define TRAVD_ODOM_QUATERNION_NORM_TOLERANCE 0.01 /* |norm - 1| accepted, then normalised */
#define TRAVD_ODOM_DEFAULT_PORT 47300u

struct travd_odom_datagram {
  uint32_t magic;
  uint16_t version;
  uint16_t header_size;
  uint32_t sequence;
  uint32_t flags;
  uint64_t timestamp_ns;
  double position_x_m;
  double position_y_m;
  double position_z_m;
  double orientation_w;
  double orientation_x;
  double orientation_y;
  double orientation_z;
  uint32_t crc32;
  uint32_t reserved;
};

#ifdef __cplusplus
#define TRAVD_ODOM_STATIC_ASSERT(condition, message) static_assert(condition, message)
#else
#define TRAVD_ODOM_STATIC_ASSERT(condition, message) _Static_assert(condition, message)
#endif

TRAVD_ODOM_STATIC_ASSERT(sizeof(double) == 8, "float64 is 8 bytes");
TRAVD_ODOM_STATIC_ASSERT(sizeof(struct travd_odom_datagram) == TRAVD_ODOM_DATAGRAM_BYTES, "datagram is 88 bytes");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, magic) == 0, "magic at 0");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, version) == 4, "version at 4");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, header_size) == 6, "header_size at 6");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, sequence) == 8, "sequence at 8");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, flags) == 12, "flags at 12");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, timestamp_ns) == 16, "timestamp_ns at 16");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, position_x_m) == 24, "position_x_m at 24");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, position_y_m) == 32, "position_y_m at 32");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, position_z_m) == 40, "position_z_m at 40");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, orientation_w) == 48, "orientation_w at 48");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, orientation_x) == 56, "orientation_x at 56");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, orientation_y) == 64, "orientation_y at 64");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, orientation_z) == 72, "orientation_z at 72");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, crc32) == TRAVD_ODOM_CRC32_OFFSET, "crc32 at 80");
TRAVD_ODOM_STATIC_ASSERT(offsetof(struct travd_odom_datagram, reserved) == 84, "reserved at 84");

#endif /* TRAVD_ODOM_H */
