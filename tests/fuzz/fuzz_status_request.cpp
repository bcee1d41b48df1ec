// Fuzz target: the status socket's request line parser
// (status/status_server: parse_status_request) and the base64 the snapshot
// reply carries (encode_base64 / decode_base64, travctl's side).
//
// Input: one request line as a client sends it (without its '\n').
// Properties: the parser never throws; an error reply echoes at most
// kMaxEchoedCmdBytes of the client's cmd (plus fixed text) and serialises as
// JSON; a watch period is within [min_watch_period_ms, 60000]; base64 of the
// input decodes back to the input.
#include <nlohmann/json.hpp>

#include "fuzz_support.hpp"
#include "status/status_server.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  const std::string_view line = fuzz::as_text(data, size);
  constexpr int kMinWatchPeriodMs = 10;
  const StatusRequest request = parse_status_request(line, kMinWatchPeriodMs);
  if (request.kind == StatusRequest::Kind::kInvalid) {
    FUZZ_CHECK(!request.error.empty());
    // "unknown cmd \"" + prefix + "...\" (N bytes)": a bounded reply.
    FUZZ_CHECK(request.error.size() <= kMaxEchoedCmdBytes + 64);
    const std::string reply = nlohmann::json{{"error", request.error}}.dump(
        -1, ' ', false, nlohmann::json::error_handler_t::strict);
    FUZZ_CHECK(!reply.empty());
  } else {
    FUZZ_CHECK(request.error.empty());
  }
  if (request.kind == StatusRequest::Kind::kWatch) {
    FUZZ_CHECK(request.watch_period_ms >= kMinWatchPeriodMs && request.watch_period_ms <= 60000);
  }

  const std::string encoded = encode_base64(data, size);
  const auto decoded = decode_base64(encoded);
  FUZZ_CHECK(decoded && decoded->size() == size && std::equal(decoded->begin(), decoded->end(), data));
  (void)decode_base64(line);  // arbitrary text: nullopt or bytes, never a crash
  return 0;
}
