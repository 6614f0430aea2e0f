# Sourced by tools/demo and tools/test (after they cd to the source tree):
# the Debian packages khep needs, and where each preset builds.
#
# khep_install_deps installs the packages that are missing. It needs root (or
# passwordless sudo) only when something is missing; otherwise it does nothing
# and costs a few dpkg queries.
KHEP_DEBS=(
  cmake ninja-build g++ pkg-config          # build
  libeigen3-dev libcli11-dev libyaml-cpp-dev libpng-dev   # host libraries
  libcpp-httplib-dev                        # khepd's web view (host/view)
  libcmocka-dev                             # unit tests
  gcc-m68k-linux-gnu g++-m68k-linux-gnu qemu-user   # robot image, big-endian proof
  clang libclang-rt-14-dev libfuzzer-14-dev # fuzzing
  clang-format                              # source layout check (tools/format)
  libunicorn-dev                            # processor-in-the-loop simulator
  python3 python3-matplotlib python3-yaml   # khep-eval report and plots
  chromium                                  # the web view's browser tests (tests/browser)
)

khep_install_deps() {
  local missing=() p
  for p in "${KHEP_DEBS[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' ||
      missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "khep: installing missing Debian packages: ${missing[*]}"
  local sudo=()
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null && sudo -n true 2>/dev/null; then
      sudo=(sudo -n)
    else
      echo "khep: not root and no passwordless sudo; install them with:" >&2
      echo "  sudo apt-get install ${missing[*]}" >&2
      return 1
    fi
  fi
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -qq &&
    "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
      apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
}

# KHEP_BUILD_DIR: the folder that holds one build folder per preset (default
# build, so preset P builds in build/P as CMakePresets.json says). tools/demo
# and tools/test share it, so the tests reuse the demo's host build. The
# scripts make a relative KHEP_BUILD_DIR absolute (from where they were
# started) before they change to the source tree.
khep_build_dir() { printf '%s/%s\n' "${KHEP_BUILD_DIR:-build}" "$1"; }

khep_known_preset() {
  case $1 in host|sanitize|m68k|m68k-test) return 0 ;; *) return 1 ;; esac
}

# khep_cpu_ticks: user + system CPU of every child this shell has waited for
# (compilers, ctest and the tests below them), in clock ticks, from
# /proc/<shell>/stat (cutime, cstime). $$ names the script's shell even inside
# $(...), so the figure is the script's. khep_stage_start and khep_stage_end
# NAME time one stage: khep_stage_end prints "NAME: W s wall, C s CPU" and
# keeps it in khep_stage_text for the summary. CPU is what a loaded machine
# does not change; wall is what CI's 15 minutes count.
khep_cpu_ticks() {
  local s
  s=$(</proc/$$/stat) || { echo 0; return; }
  s=${s##*) }
  # shellcheck disable=SC2086
  set -- $s
  echo $(( ${14} + ${15} ))
}
khep_clk_tck=$(getconf CLK_TCK 2>/dev/null || echo 100)
khep_stage_start() {
  khep_stage_t0=$(date +%s)
  khep_stage_c0=$(khep_cpu_ticks)
}
khep_stage_end() {
  local c=$(( $(khep_cpu_ticks) - khep_stage_c0 ))
  khep_stage_text="$1: $(( $(date +%s) - khep_stage_t0 )) s wall, $(( c / khep_clk_tck )).$(( c % khep_clk_tck * 10 / khep_clk_tck )) s CPU"
  echo "=== $khep_stage_text"
}

khep_cores() { nproc 2>/dev/null || echo 2; }
khep_jobs() { echo "${KHEP_JOBS:-$(khep_cores)}"; }
# Tests at once: 3 per core, since most wait on pseudo-terminals and children.
khep_test_jobs() { echo "${KHEP_TEST_JOBS:-$(( 3 * $(khep_cores) ))}"; }

# khep_configure PRESET DIR WERROR(ON|OFF) [FAST(ON|OFF)]: configure PRESET
# into DIR (made if missing, with its parents), warnings as errors or not, and
# with FAST ON only what the tests outside the label slow need
# (KHEP_ONLY_FAST_TESTS; default OFF: everything), said explicitly on the
# command line so that no stale cache or environment decides it. The output
# goes to DIR/configure.log and is shown only when configuring fails.
khep_configure() {
  local preset=$1 dir=$2 werror=$3 fast=${4:-OFF} log
  mkdir -p "$dir" || { echo "khep: cannot create the build folder $dir" >&2; return 1; }
  log="$dir/configure.log"
  if ! cmake --preset "$preset" -B "$dir" -DKHEP_WERROR="$werror" \
      -DKHEP_ONLY_FAST_TESTS="$fast" >"$log" 2>&1; then
    cat "$log" >&2
    echo "khep: configuring preset $preset in $dir failed (log: $log)" >&2
    return 1
  fi
  # What the build will really use, read back from the cache.
  if ! grep -qx "KHEP_WERROR:BOOL=$werror" "$dir/CMakeCache.txt"; then
    echo "khep: $dir/CMakeCache.txt does not say KHEP_WERROR:BOOL=$werror" >&2
    return 1
  fi
}
