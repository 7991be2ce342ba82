// NMEA 0183 sentence helpers (the nav.nmea decoder is registered through decoders.h).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace auvkit::decode {

// The NMEA checksum of a sentence body: the XOR of every byte between '$' (or '!') and '*'.
uint8_t nmea_checksum(std::string_view body);

// "$" + body + "*HH" with the checksum in upper-case hex: nmea_sentence("GPHDT,274.07,T") ==
// "$GPHDT,274.07,T*03".
std::string nmea_sentence(std::string_view body);

}  // namespace auvkit::decode
