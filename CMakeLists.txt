cmake_minimum_required(VERSION 3.25)
project(mantafsi VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(MANTAFSI_NATIVE "Tune for the build machine (-march=native); never for what ships" OFF)
option(MANTAFSI_BUILD_TESTS "Build the test suites" ON)
option(MANTAFSI_BUILD_BENCH "Build the benchmarks" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
    set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/Warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
set(BLA_VENDOR OpenBLAS)
find_package(LAPACK REQUIRED)

add_subdirectory(engine)
add_subdirectory(render)
add_subdirectory(server)

if(MANTAFSI_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(MANTAFSI_BUILD_BENCH)
    add_subdirectory(bench)
endif()
