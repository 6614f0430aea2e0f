// libFuzzer target for khepd's configuration reader (host/app/
// khepd_config: LoadConfigText, the reader of --config files and of the
// copy a .klog keeps) and the duration parser of the command line.
// Contract checked:
//  - LoadConfigText applies the text or throws ConfigError; nothing else
//    escapes (main turns ConfigError into exit 2);
//  - an accepted configuration, stored as ToYaml() writes it (as khepd
//    stores it in the .klog), loads again to the same configuration.
#include <cstddef>
#include <cstdint>
#include <string>

#include "fuzz_files.hpp"
#include "khep/app/khepd_config.hpp"

using khep::fuzz::Broken;
namespace app = khep::app;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  if (size <= 32) {
    try {
      (void)app::ParseDurationMs(text);
    } catch (const app::ConfigError&) {
    }
  }
  app::Config c;
  try {
    app::LoadConfigText(text, "fuzz.yaml", &c);
  } catch (const app::ConfigError&) {
    return 0;
  }
  app::ResolveDefaults(&c);
  const std::string stored = c.ToYaml();
  app::Config back;
  try {
    app::LoadConfigText(stored, "stored.yaml", &back);
  } catch (const app::ConfigError&) {
    Broken("an accepted configuration, stored, does not load again");
  }
  app::ResolveDefaults(&back);
  if (back.ToYaml() != stored) Broken("a stored configuration loads back different");
  return 0;
}
