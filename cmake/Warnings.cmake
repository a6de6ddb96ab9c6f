# Compile options shared by every mantafsi target.
add_library(mantafsi_options INTERFACE)
target_compile_options(mantafsi_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(MANTAFSI_NATIVE)
    target_compile_options(mantafsi_options INTERFACE -march=native)
else()
    # What ships must run on any x86-64-v3 machine (AVX2 + FMA).
    target_compile_options(mantafsi_options INTERFACE -march=x86-64-v3)
endif()
