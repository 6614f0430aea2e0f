# Big-endian proof: portable C (and the host's fixed-point C++ cores) built for m68k-linux,
# linked statically and run by ctest under qemu-m68k. KHEP_TARGET=m68k-test.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR m68k)
set(CMAKE_C_COMPILER m68k-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER m68k-linux-gnu-g++)
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static")
set(CMAKE_FIND_ROOT_PATH /usr/m68k-linux-gnu)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
find_program(KHEP_QEMU_M68K qemu-m68k REQUIRED)
set(CMAKE_CROSSCOMPILING_EMULATOR "${KHEP_QEMU_M68K}")
set(KHEP_TARGET m68k-test CACHE STRING "" FORCE)
