# Robot build: Debian's gcc-m68k-linux-gnu used as a freestanding CPU32 compiler.
# Nothing from the m68k-linux C library is linked; libgcc supplies the soft-float and
# 64-bit helpers. KHEP_TARGET=robot.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR m68k)
set(CMAKE_C_COMPILER m68k-linux-gnu-gcc)
set(CMAKE_ASM_COMPILER m68k-linux-gnu-gcc)
set(CMAKE_OBJCOPY m68k-linux-gnu-objcopy CACHE FILEPATH "")
set(CMAKE_SIZE m68k-linux-gnu-size CACHE FILEPATH "")
set(CMAKE_C_FLAGS_INIT "-mcpu=cpu32 -msoft-float -ffreestanding -fno-builtin -nostdlib -fno-pic -Os -ffunction-sections -fdata-sections -fno-jump-tables")
set(CMAKE_ASM_FLAGS_INIT "-mcpu=cpu32 -msoft-float")
set(CMAKE_EXE_LINKER_FLAGS_INIT "-mcpu=cpu32 -msoft-float -nostdlib -nostartfiles -static")
# libgcc last on every link line (after all project libraries, whatever their
# order), by its full path since -nostdlib drops it. -fno-jump-tables keeps
# .text free of inline case tables, so tests/image can decode every word of it.
execute_process(COMMAND m68k-linux-gnu-gcc -mcpu=cpu32 -msoft-float -print-libgcc-file-name
  OUTPUT_VARIABLE KHEP_K2_LIBGCC OUTPUT_STRIP_TRAILING_WHITESPACE)
set(CMAKE_C_STANDARD_LIBRARIES "${KHEP_K2_LIBGCC}")
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(KHEP_TARGET robot CACHE STRING "" FORCE)
