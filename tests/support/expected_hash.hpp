// The bit-exactness programs' shared check (test_amcl_hash, test_slam_hash):
// the hash a scenario produced against the one its expected-hash file
// records (produced on x86-64; the m68k-test build runs the same program
// under qemu-m68k). Portable: khep_check.h, no CMocka.
//
//   <program> <expected-hash-file>     check (exit 1 on mismatch)
//   <program> --print                  print the hash only
#pragma once

#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstring>

#include "khep_check.h"

namespace khep::testing {

// The first line of path that is not a '#' comment, as hexadecimal.
inline bool ReadExpectedHash(const char* path, uint64_t* want) {
  FILE* f = std::fopen(path, "r");
  if (!f) {
    printf("  cannot open %s\n", path);
    return false;
  }
  char line[128] = {0};
  bool found = false;
  while (std::fgets(line, sizeof line, f)) {
    if (line[0] == '#') continue;
    if (std::sscanf(line, "%" SCNx64, want) == 1) {
      found = true;
      break;
    }
  }
  std::fclose(f);
  return found;
}

// Runs scenario (a case that sets *hash), then, unless --print, a case that
// compares *hash with the file's. Returns the process exit code.
inline int RunHashProgram(const char* name, int argc, char** argv, void (*scenario)(void),
                          const char* scenario_name, const uint64_t* hash) {
  if (argc < 2) {
    printf("usage: %s <expected-hash-file> | --print\n", name);
    return 2;
  }
  static const char* path;
  static const uint64_t* got;
  path = std::strcmp(argv[1], "--print") == 0 ? nullptr : argv[1];
  got = hash;
  struct Check {
    static void Matches(void) {
      if (!path) return;
      uint64_t want = 0;
      const bool found = ReadExpectedHash(path, &want);
      KCHECK(found);
      if (found && want != *got)
        printf("  expected %016" PRIx64 ", got %016" PRIx64 "\n", want, *got);
      KCHECK(found && want == *got);
    }
  };
  const struct kcheck_case cases[] = {{scenario_name, scenario},
                                      {"test_hash_matches_x86_64", Check::Matches}};
  return kcheck_run(name, cases, KCHECK_COUNT(cases));
}

}  // namespace khep::testing
