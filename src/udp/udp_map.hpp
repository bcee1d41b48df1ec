// UDP map output for the motor controller, all of it: the wire format
// (udp/map_wire.hpp), the sender (udp/map_sender.hpp) and the receiver-side
// reassembler (udp/map_reassembler.hpp). Include the part you use; this
// header is for code that uses all three (the daemon, its tests).
#pragma once

#include "udp/map_reassembler.hpp"
#include "udp/map_sender.hpp"
#include "udp/map_wire.hpp"
