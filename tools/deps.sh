# Sourced by tools/test and tools/demo: install the Debian packages khep needs
# that are missing. Needs root (or passwordless sudo) only when something is
# missing; otherwise it does nothing and costs a few dpkg queries.
KHEP_DEBS=(
  cmake ninja-build g++ pkg-config          # build
  libeigen3-dev libcli11-dev libyaml-cpp-dev libpng-dev   # host libraries
  libcmocka-dev                             # unit tests
  gcc-m68k-linux-gnu g++-m68k-linux-gnu qemu-user   # robot image, big-endian proof
  clang libclang-rt-14-dev libfuzzer-14-dev # fuzzing
  libunicorn-dev                            # processor-in-the-loop simulator
  python3 python3-matplotlib python3-yaml   # khep-eval report and plots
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
