# size_report.cmake: print the robot image's size and fail over budget.
#   cmake -DSIZE=<m68k size> -DELF=<image.elf> -DTEXT_BUDGET=<bytes>
#         -DRAM_BUDGET=<bytes> [-DS37=<image.s37>] -P size_report.cmake
# text = code + read-only data (Berkeley "size"), RAM = data + bss.
execute_process(COMMAND ${SIZE} -B ${ELF} OUTPUT_VARIABLE out RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "size failed on ${ELF}")
endif()
string(REGEX MATCH "\n[ \t]*([0-9]+)[ \t]+([0-9]+)[ \t]+([0-9]+)" m "${out}")
if(NOT m)
  message(FATAL_ERROR "cannot parse size output:\n${out}")
endif()
set(text ${CMAKE_MATCH_1})
set(data ${CMAKE_MATCH_2})
set(bss ${CMAKE_MATCH_3})
math(EXPR ram "${data} + ${bss}")
math(EXPR text_pct "100 * ${text} / ${TEXT_BUDGET}")
math(EXPR ram_pct "100 * ${ram} / ${RAM_BUDGET}")
message("khep-firmware size: text ${text} B (budget ${TEXT_BUDGET}, ${text_pct} %), "
        "data ${data} B + bss ${bss} B = ${ram} B (budget ${RAM_BUDGET}, ${ram_pct} %)")
if(text GREATER TEXT_BUDGET OR ram GREATER RAM_BUDGET)
  # Remove the image so that the next build links (and fails) again.
  file(REMOVE ${ELF} ${S37})
  message(FATAL_ERROR "khep-firmware over budget")
endif()
