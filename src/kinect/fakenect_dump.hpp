// Start-up validation of a fakenect dump, and what Debian's fakenect does.
//
// fakenect (Debian libfreenect 0.5.3, /usr/lib/x86_64-linux-gnu/fakenect/
// libfreenect.so.0.5, selected with LD_LIBRARY_PATH) replaces libfreenect with
// a player of a directory named by the environment variable FAKENECT_PATH.
// Established from its source and its binary, and checked by tests/kinect:
//   * Dump: DIR/INDEX.txt lists file names, one per line, played in order.
//     A name is "<type>-<record time s, double>-<timestamp, uint>..." (parsed
//     with "%c-%lf-%u"); type 'd' = depth (one header line, e.g.
//     "P5 640 480 65535\n", then 640*480 little-endian uint16 raw values),
//     'r' = rgb (header line + 640*480*3 bytes), 'a' = a raw
//     freenect_raw_tilt_state (12 bytes); anything else is paced and ignored.
//   * One INDEX line per freenect_process_events call (the _timeout variant
//     ignores its timeout). 'd' calls the depth callback with the file's
//     timestamp field; 'a' replaces the tilt state that
//     freenect_get_tilt_state returns (freenect_update_tilt_state is a no-op);
//     an 'a' file of the wrong size only prints a warning once.
//   * Pacing: before each record it sleeps (time - previous time) minus the
//     time spent since the previous call returned (sleep() + usleep()); no
//     sleep before the first record, nor before the record that follows one
//     whose time field is 0.0. Backwards time does not sleep; a large forward
//     gap blocks process_events that long (and so delays stop()).
//   * End of INDEX (EOF, or an empty line): prints "Warning: No more lines in
//     [DIR]" and returns -1 from every later call. It does not loop (0.5.3 has
//     no FAKENECT_LOOP), does not exit, and freenect_shutdown/freenect_init/
//     freenect_open_device do not rewind it: the rest of the process sees a
//     device that opens and then fails at once.
//   * Fatal input: exit(1) from inside freenect_process_events, with a line on
//     stdout, when FAKENECT_PATH is unset, INDEX.txt or a listed file cannot be
//     opened, or a played 'd' file (an 'r' file only once video is started,
//     which travd never does) has no newline. A 'd' file shorter than its
//     header + 614400 bytes is copied past its end (heap over-read).
//   * freenect_open_device succeeds with a NULL device pointer; callbacks get
//     the fake pointer 0x4d2; freenect_get_user/set_user ignore the device.
//     All state is process-global: one fake device per process.
// Because bad input ends the process from inside the driver, the dump is
// validated up front and reported as an InputError instead.
//
// Contract: validate_fakenect_dump checks exactly the conditions above that
// would exit or over-read, for the records fakenect plays (up to the first
// empty line), plus unparsable names. It throws InputError "DIR/INDEX.txt:LINE:
// message" (or "DIR/INDEX.txt: ..." when the index is missing) and returns the
// number of depth records. Start-up only: it reads whole files.
#pragma once

#include <cstddef>
#include <string>

namespace travd::kinect {

inline constexpr const char* kFakenectPathVariable = "FAKENECT_PATH";

std::size_t validate_fakenect_dump(const std::string& dump_dir);

// True when the libfreenect this process resolved is the fakenect shim
// (its file lives in a directory named "fakenect").
bool fakenect_loaded();

}  // namespace travd::kinect
