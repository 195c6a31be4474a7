# Warnings for every powderdem target (not for generated protobuf code).
function(powderdem_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
endfunction()
