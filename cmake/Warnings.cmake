# Instruction set, for every target of the project alike: Eigen's memory alignment (and so the
# layout of every class holding an Eigen member) depends on it, so mixing flags between a library
# and its user is an ABI break, not a tuning choice.
if(MANTAFSI_NATIVE)
    add_compile_options(-march=native)
else()
    # What ships must run on any x86-64-v3 machine (AVX2 + FMA).
    add_compile_options(-march=x86-64-v3)
endif()

# Warnings shared by every mantafsi target.
add_library(mantafsi_options INTERFACE)
target_compile_options(mantafsi_options INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
