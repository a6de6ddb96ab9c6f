find_package(GTest REQUIRED)
include(GoogleTest)

# mantafsi_test(<name> SOURCES ... LIBS ... LABELS ... [TIMEOUT s])
# One GoogleTest executable; each TEST becomes a ctest test carrying the labels.
function(mantafsi_test name)
    cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
    if(NOT T_TIMEOUT)
        set(T_TIMEOUT 120)
    endif()
    add_executable(${name} ${T_SOURCES})
    target_link_libraries(${name} PRIVATE ${T_LIBS} mantafsi_options GTest::gtest_main)
    gtest_discover_tests(${name} DISCOVERY_MODE PRE_TEST
        PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT})
endfunction()

# Every folder below unit/, verification/ and integration/ with a CMakeLists.txt is a suite.
# MANTAFSI_TEST_SUITES (folder names, e.g. "caseio;panel") limits a build to the suites being
# worked on; empty means all.
set(MANTAFSI_TEST_SUITES "" CACHE STRING "Test suite folders to build (empty: all)")
foreach(kind unit verification integration)
    file(GLOB suites LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/${kind}/*)
    foreach(suite ${suites})
        get_filename_component(suiteName ${suite} NAME)
        if(MANTAFSI_TEST_SUITES AND NOT suiteName IN_LIST MANTAFSI_TEST_SUITES)
            continue()
        endif()
        if(EXISTS ${suite}/CMakeLists.txt)
            add_subdirectory(${suite})
        endif()
    endforeach()
endforeach()
