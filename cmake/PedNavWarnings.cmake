# Warnings for PedNav's own targets; third-party headers come in as SYSTEM.
function(pednav_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic)
endfunction()
