mantafsi_bench(vortex_bench SOURCES VortexBench.cpp LIBS mantafsi_vortex)

# Offline generator (and checker) of the kernel's Chebyshev tables; not run by the build.
add_executable(vortex_kernel_fit KernelFit.cpp)
target_link_libraries(vortex_kernel_fit PRIVATE mantafsi_options)
