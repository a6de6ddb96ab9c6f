find_package(benchmark REQUIRED)

# mantafsi_bench(<name> SOURCES ... LIBS ...): a Google Benchmark executable (never in ctest).
function(mantafsi_bench name)
    cmake_parse_arguments(B "" "" "SOURCES;LIBS" ${ARGN})
    add_executable(${name} ${B_SOURCES})
    target_link_libraries(${name} PRIVATE ${B_LIBS} mantafsi_options benchmark::benchmark)
endfunction()

file(GLOB suites LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(suite ${suites})
    if(EXISTS ${suite}/CMakeLists.txt)
        add_subdirectory(${suite})
    endif()
endforeach()
