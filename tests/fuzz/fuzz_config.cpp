// Fuzz target: the config loader (config/config: parse_config,
// parse_daemon_config, to_toml) on arbitrary text.
//
// Properties: every refusal is an InputError (the contract: no other
// exception, no crash, whatever toml++ makes of the bytes); a config that
// parses prints (to_toml) as text that parses back to the same printed text,
// which is what `travd check-config --print` promises.
#include "config/config.hpp"
#include "core/error.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace travd;
  const std::string_view text = fuzz::as_text(data, size);
  TravdConfig config;
  try {
    config = parse_config(text, "fuzz.toml");
  } catch (const InputError&) {
    return 0;
  }
  const std::string printed = to_toml(config);
  try {
    FUZZ_CHECK(to_toml(parse_config(printed, "printed.toml")) == printed);
  } catch (const InputError& e) {
    std::fprintf(stderr, "to_toml output refused: %s\n--- printed:\n%s\n", e.what(), printed.c_str());
    std::abort();
  }
  try {
    (void)parse_daemon_config(text, "fuzz.toml");
  } catch (const InputError&) {
  }
  return 0;
}
