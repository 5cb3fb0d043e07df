# Warning flags for slvnav's own targets (never global CMAKE_CXX_FLAGS).
function(slvnav_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
endfunction()
