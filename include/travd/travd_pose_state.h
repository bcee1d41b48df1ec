/*
 * travd_pose_state.h - how travd placed the frames behind a published map:
 * one 32-bit word, pose_state, carried by the shm header (travd_shm.h) and by
 * every UDP map datagram (travd_udp.h). Public C99; no travd library needed.
 *
 * Purpose: degraded_bits says that the pose is unreliable; this word says
 * why and which pose source is in charge, so a controller can tell "travd's
 * depth odometry cannot see motion along the floor" (slow down, trust the
 * wheels) from "the base odometry stopped" (stop).
 *
 * Contract:
 *  - The word describes the NEWEST frame the pose stage looked up when the map
 *    was published; that frame may be newer than the map's capture time (a
 *    frame whose pose was unavailable is not fused, but its state is shown).
 *  - 0 altogether: the writer does not report it (a travd older than this
 *    header wrote 0 in the same place).
 *  - Bits 0-7 status, 8-15 reason, 16-23 weak axes, 24-31 source; read them
 *    with the TRAVD_POSE_STATE_* macros. Values not listed here may appear in
 *    later versions: treat an unknown reason as "unreliable, no detail".
 */
#ifndef TRAVD_TRAVD_POSE_STATE_H
#define TRAVD_TRAVD_POSE_STATE_H

#include <stdint.h>

#define TRAVD_POSE_STATE_STATUS(word) ((uint32_t)(word)&0xFFu)
#define TRAVD_POSE_STATE_REASON(word) (((uint32_t)(word) >> 8) & 0xFFu)
#define TRAVD_POSE_STATE_WEAK_AXES(word) (((uint32_t)(word) >> 16) & 0xFFu)
#define TRAVD_POSE_STATE_SOURCE(word) (((uint32_t)(word) >> 24) & 0xFFu)
#define TRAVD_POSE_STATE_MAKE(status, reason, weak_axes, source)                                    \
  ((uint32_t)((status)&0xFFu) | ((uint32_t)((reason)&0xFFu) << 8) | ((uint32_t)((weak_axes)&0xFFu) << 16) | \
   ((uint32_t)((source)&0xFFu) << 24))

/* Status: 0 = not reported. */
#define TRAVD_POSE_STATUS_GOOD 1u
#define TRAVD_POSE_STATUS_UNRELIABLE 2u  /* fused, map flagged TRAVD_SHM_DEGRADED_POSE_UNRELIABLE */
#define TRAVD_POSE_STATUS_UNAVAILABLE 3u /* not fused: the map shown is from earlier frames */

/* Source: the daemon's pose.source. 0 = not reported. */
#define TRAVD_POSE_SOURCE_REPLAY 1u   /* a recorded sequence's ground truth */
#define TRAVD_POSE_SOURCE_UDP 2u      /* the robot base's odometry datagrams (travd_odom.h) */
#define TRAVD_POSE_SOURCE_NONE 3u     /* a standing robot: gravity only */
#define TRAVD_POSE_SOURCE_ICP 4u      /* travd's own depth odometry */
#define TRAVD_POSE_SOURCE_ICP_UDP 5u  /* the depth odometry refining the base's odometry */

/* Reason (why the status is not good; 0 = none). */
#define TRAVD_POSE_REASON_NONE 0u
#define TRAVD_POSE_REASON_NO_GROUND_TRUTH 1u    /* replay frame without a ground-truth pose */
#define TRAVD_POSE_REASON_NO_GRAVITY 2u         /* no usable gravity on this frame */
#define TRAVD_POSE_REASON_ODOMETRY_EMPTY 3u     /* no base odometry received yet */
#define TRAVD_POSE_REASON_ODOMETRY_TOO_OLD 4u   /* frame older than the odometry kept */
#define TRAVD_POSE_REASON_ODOMETRY_TOO_NEW 5u   /* base odometry stopped or lags */
#define TRAVD_POSE_REASON_ODOMETRY_GAP 6u       /* base odometry samples too far apart */
#define TRAVD_POSE_REASON_ODOMETRY_CONTENDED 7u /* odometry writer kept interrupting the read */
#define TRAVD_POSE_REASON_ICP_DEGENERATE 8u     /* depth odometry: some directions unobserved (weak axes) */
#define TRAVD_POSE_REASON_ICP_LOST 9u           /* depth odometry lost track; restarts at the prediction */
#define TRAVD_POSE_REASON_ICP_NO_START 10u      /* depth odometry has no start pose yet */
#define TRAVD_POSE_REASON_ODOMETRY_IMPLAUSIBLE 11u /* base odometry refused: position, speed or turn rate absurd */

/* Weak axes (ICP sources): the twist axes of the CAMERA OPTICAL frame (x right,
 * y down, z forward) the depth could not observe, taken from the prior or
 * constant velocity. A floor-only view typically gives RY (yaw for a camera
 * pitched at the floor) and TX/TZ (motion along the floor). */
#define TRAVD_POSE_WEAK_RX (1u << 0)
#define TRAVD_POSE_WEAK_RY (1u << 1)
#define TRAVD_POSE_WEAK_RZ (1u << 2)
#define TRAVD_POSE_WEAK_TX (1u << 3)
#define TRAVD_POSE_WEAK_TY (1u << 4)
#define TRAVD_POSE_WEAK_TZ (1u << 5)

/* Names for logs (travd's status document uses the same words); "unknown" for
 * a value this header does not list. */
static inline const char* travd_pose_status_name(uint32_t status) {
  switch (status) {
    case 0u: return "not_reported";
    case TRAVD_POSE_STATUS_GOOD: return "good";
    case TRAVD_POSE_STATUS_UNRELIABLE: return "unreliable";
    case TRAVD_POSE_STATUS_UNAVAILABLE: return "unavailable";
    default: return "unknown";
  }
}
static inline const char* travd_pose_source_name(uint32_t source) {
  switch (source) {
    case 0u: return "not_reported";
    case TRAVD_POSE_SOURCE_REPLAY: return "replay";
    case TRAVD_POSE_SOURCE_UDP: return "udp";
    case TRAVD_POSE_SOURCE_NONE: return "none";
    case TRAVD_POSE_SOURCE_ICP: return "icp";
    case TRAVD_POSE_SOURCE_ICP_UDP: return "icp+udp";
    default: return "unknown";
  }
}
static inline const char* travd_pose_reason_name(uint32_t reason) {
  switch (reason) {
    case TRAVD_POSE_REASON_NONE: return "none";
    case TRAVD_POSE_REASON_NO_GROUND_TRUTH: return "no_ground_truth";
    case TRAVD_POSE_REASON_NO_GRAVITY: return "no_gravity";
    case TRAVD_POSE_REASON_ODOMETRY_EMPTY: return "odometry_empty";
    case TRAVD_POSE_REASON_ODOMETRY_TOO_OLD: return "odometry_too_old";
    case TRAVD_POSE_REASON_ODOMETRY_TOO_NEW: return "odometry_too_new";
    case TRAVD_POSE_REASON_ODOMETRY_GAP: return "odometry_gap";
    case TRAVD_POSE_REASON_ODOMETRY_CONTENDED: return "odometry_contended";
    case TRAVD_POSE_REASON_ICP_DEGENERATE: return "icp_degenerate";
    case TRAVD_POSE_REASON_ICP_LOST: return "icp_lost";
    case TRAVD_POSE_REASON_ICP_NO_START: return "icp_no_start";
    case TRAVD_POSE_REASON_ODOMETRY_IMPLAUSIBLE: return "odometry_implausible";
    default: return "unknown";
  }
}

#endif /* TRAVD_TRAVD_POSE_STATE_H */
